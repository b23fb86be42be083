"""FMI 3.0 arrays whose size a structural parameter gives (the fixture types3's sized_in and
sized_out, of its n = 3), and array connectors of another shape than the FMU's variable: run,
or refused saying what the sizes are."""

import io
import zipfile

import pytest

from phantom_cosim.master.parameters import ParameterValueError, resolve_parameters
from phantom_cosim.master.run import simulate
from phantom_cosim.master.ssp import SystemDescriptionError, load_system
from test_foreign_fmus import write_ssp

VECTOR = '<ssc:Real/><ssc:Dimension size="3"/>'  # an SSP 2.0 array connector of 3


def pair(foreign, target, out_shape=VECTOR, in_shape=VECTOR, start="sized_out", end="sized_in"):
    """types3 into types3, src.{start} -> ft.{end} as array connectors of the given shapes."""
    return write_ssp(target, {"src": foreign["types3"], "ft": foreign["types3"]},
                     {"src": [(start.partition("[")[0], "output", out_shape)],
                      "ft": [(end.partition("[")[0], "input", in_shape)]},
                     [("src", start, "ft", end)])


def test_an_array_sized_by_a_structural_parameter_runs_at_the_size_of_its_start(foreign, tmp_path):
    result = simulate(pair(foreign, tmp_path / "sized.ssp"))
    assert result.complete and len(result.time) == 11
    # src passes its inputs' starts 7 8 9 on; ft passes what it gets.
    assert [list(row) for row in result.vector("ft.sized_out")] == [[7.0, 8.0, 9.0]] * 11
    assert [name for name in result.names if name.startswith("ft.sized_out")] == [
        "ft.sized_out[1]", "ft.sized_out[2]", "ft.sized_out[3]"]
    with load_system(tmp_path / "sized.ssp") as system:
        with pytest.raises(ParameterValueError, match=r"^parameter ft.n: ft.n is a structural parameter, which the "
                                                      r"master does not set \(it enters no Configuration Mode\)"):
            resolve_parameters(system, {"ft.n": 4})


def types3_edited(foreign, target, old: bytes, new: bytes):
    """types3 with ``old`` replaced by ``new`` in its modelDescription.xml."""
    out = io.BytesIO()
    with zipfile.ZipFile(foreign["types3"]) as source, zipfile.ZipFile(out, "w") as copy:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":
                assert old in data
                data = data.replace(old, new)
            copy.writestr(item, data)
    target.write_bytes(out.getvalue())
    return {"types3": target}


N = b'<UInt64 name="n" valueReference="29" causality="structuralParameter" variability="fixed" start="3"'


@pytest.mark.parametrize("old, new, message", [
    (N, N.replace(b'start="3"', b'start="3 3"'), "29, UInt64 n, whose start '3 3' is not a size"),
    (N, N.replace(b'start="3"', b'start="3.0"').replace(b"UInt64", b"Float64"),
     "29, Float64 n, whose start '3.0' is not a size"),
    (N, N.replace(b' start="3"', b"").replace(b'"fixed"', b'"tunable"'), "29, UInt64 n, which has no start value"),
    (b'<Dimension valueReference="29"/>', b'<Dimension valueReference="99"/>', "99, which no variable has"),
])
def test_a_size_that_cannot_be_read_from_its_structural_parameter_is_refused_naming_it(foreign, tmp_path, old, new,
                                                                                        message):
    """fmpy reads such a size with int() and says only "invalid literal for int()"."""
    broken = types3_edited(foreign, tmp_path / "broken.fmu", old, new)
    with pytest.raises(SystemDescriptionError) as refused:
        load_system(pair(broken, tmp_path / "broken.ssp"))
    text = str(refused.value)
    assert text.startswith("component src: resources/src.fmu: modelDescription.xml cannot be read: variable ")
    assert "variable sized_in: its Dimension names the value reference " + message in text and "int()" not in text


def test_a_size_given_by_a_variable_that_is_no_structural_parameter_is_refused(foreign, tmp_path):
    broken = types3_edited(foreign, tmp_path / "broken.fmu", N, N.replace(b"structuralParameter", b"parameter"))
    with pytest.raises(SystemDescriptionError, match=r"variable sized_in: its Dimension's size is UInt64 n of "
                                                     r"causality parameter; FMI 3.0 sizes an array by a UInt64 "
                                                     r"structural parameter$"):
        load_system(pair(broken, tmp_path / "broken.ssp"))


@pytest.mark.parametrize("dimensions, declared", [
    ('<ssc:Dimension size="1"/><ssc:Dimension size="3"/>', "an array of 1 x 3"),
    ('<ssc:Dimension size="3"/><ssc:Dimension size="1"/>', "an array of 3 x 1"),
    ('<ssc:Dimension size="4"/>', "an array of 4"),
    ('<ssc:Dimension size="2"/>', "an array of 2"),
])
def test_an_array_connector_of_another_shape_than_the_fmus_variable_is_refused_naming_both(foreign, tmp_path,
                                                                                           dimensions, declared):
    shape = "<ssc:Real/>" + dimensions
    with pytest.raises(SystemDescriptionError, match=rf"^component src: array connector vec_out is declared "
                                                     rf"{declared}, but src.fmu's vec_out is an array of 3$"):
        load_system(pair(foreign, tmp_path / "shape.ssp", shape, shape, "vec_out", "vec_in"))


def test_a_connection_to_an_element_an_array_connector_lacks_names_its_elements(foreign, tmp_path):
    ssp = pair(foreign, tmp_path / "element.ssp", start="vec_out[4]", end="vec_in[1]")
    with pytest.raises(SystemDescriptionError, match=r"component src declares no connector 'vec_out\[4\]' \(its "
                                                     r"connector vec_out has the elements vec_out\[1\], vec_out\[2\], "
                                                     r"vec_out\[3\]\)$"):
        load_system(ssp)
