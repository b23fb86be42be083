"""check's fmpy validation: the structured-name rule decided by one regular expression, as fmpy's
own parser of the FMI 2.0 grammar decides it."""

from types import SimpleNamespace

import pytest
from fmpy.validation import _validate_variable_names

from phantom_cosim.app.validation import STRUCTURED_NAME, structured_name_problems, validation_problems

NAMES = [
    # legal
    "q", "q[1]", "waypoints[2,3]", "plant.q[1]", "a.b.c", "a[1].b[2,3].c", "_x9", "der(x)", "der(a.b[1])",
    "der(x,2)", "'quoted name'", "'a[1]!#$%&()*+,-./:;<>=?@^{}|~ '", "'it\\'s'", "'a\\\\b'", "x.'y z'[4]",
    # illegal
    "", "1abc", "a b", "a[", "a[]", "a[1,]", "a..b", ".a", "a.", "der()", "der(x,)", "der(x, 2)", "q[ 1]",
    "''", "'a", "a'b'", "a-b", "der(x)y", "é", "a[1][2]",
]


def fmpys_verdicts(names):
    variables = [SimpleNamespace(name=name, sourceline=i) for i, name in enumerate(names)]
    described = SimpleNamespace(variableNamingConvention="structured", modelVariables=variables)
    rejected = {problem.split('"')[1] for problem in _validate_variable_names(described)}
    return [name not in rejected for name in names]


def test_the_regular_expression_accepts_exactly_the_names_fmpys_parser_accepts():
    ours = [STRUCTURED_NAME.fullmatch(name) is not None for name in NAMES]
    theirs = fmpys_verdicts(NAMES)
    assert ours == theirs, [(n, o, t) for n, o, t in zip(NAMES, ours, theirs) if o != t]
    assert any(theirs) and not all(theirs)  # both kinds are among the cases


@pytest.mark.parametrize("name, legal", [
    ("'it\\'s'", True), ("'a\\\\b'", True), ("'why\\?'", True), ("'bell\\a'", True),
    ("'\\q'", False), ("'tab\there'", False), ("'new\nline'", False),
])
def test_a_quoted_name_escapes_as_the_standard_says(name, legal):
    """An escape is a backslash and one of ' " ? \\ a b f n r t v (FMI 2.0, 2.2.9). fmpy's parser
    reads some of its grammar's escapes as the characters they stand for, and takes a lone
    backslash, a tab or a line feed inside quotes: here the standard decides."""
    assert (STRUCTURED_NAME.fullmatch(name) is not None) is legal


def test_an_illegal_name_is_a_problem_named_with_its_line():
    described = SimpleNamespace(modelVariables=[SimpleNamespace(name="ok[1]", sourceline=3),
                                                SimpleNamespace(name="not ok", sourceline=4)])
    assert structured_name_problems(described) == [
        '"not ok" (line 4) is not a legal variable name for naming convention "structured".']


@pytest.mark.parametrize("component", ["planner", "controller", "plant"])
def test_the_projects_fmus_have_no_problem_as_fmpy_finds_none(native_fmus, component):
    from fmpy.validation import validate_fmu

    assert validation_problems(native_fmus[component]) == validate_fmu(str(native_fmus[component])) == []
