"""MkDocs hook: the pages written from the code rather than by hand.

- ``reference/cli.md`` from the command line's argparse parsers (``app/cli.py``'s ``make_parser``);
- ``reference/fmus.md`` from each block's Python FMU class, whose ``to_xml`` is the
  ``modelDescription.xml`` the build writes (tests/test_docs.py checks that the page's variables
  are the built FMUs').

The pages describe this checkout's code, so its ``src`` comes first on the path whatever
phantom_cosim is installed.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

SOURCE = Path(__file__).resolve().parent.parent / "src"
if str(SOURCE) not in sys.path:
    sys.path.insert(0, str(SOURCE))

WIDTH = 100  # the usage lines' width, whatever the terminal building the site


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _arguments_table(parser: argparse.ArgumentParser) -> list[str]:
    formatter = parser.formatter_class(prog=parser.prog, width=WIDTH)
    rows = ["| argument | what it does |", "|---|---|"]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) or action.help == argparse.SUPPRESS:
            continue
        metavar = formatter._format_args(action, action.dest.upper()) if action.nargs != 0 else ""
        names = ", ".join(action.option_strings) or metavar
        shown = f"{names} {metavar}" if action.option_strings and metavar else names
        rows.append(f"| `{_cell(shown)}` | {_cell(formatter._expand_help(action)) if action.help else ''} |")
    return rows


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = parser.formatter_class(prog=parser.prog, width=WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def cli_reference() -> str:
    """The command line's reference: every subcommand with its usage, description, options and examples."""
    from phantom_cosim.app.cli import make_parser

    parser = make_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    lines = ["# Command line", "",
             "Written from the parsers of `src/phantom_cosim/app/cli.py` when the site is built: what "
             "`phantom-cosim COMMAND --help` prints.", "",
             "```text", _usage(parser), "```", "", parser.description, "", *_arguments_table(parser), ""]
    for name, command in commands.choices.items():
        lines += [f"## {name}", "", "```text", _usage(command), "```", "", command.description.strip(), "",
                  *_arguments_table(command), ""]
        if command.epilog:
            lines += ["```text", command.epilog.strip(), "```", ""]
    return "\n".join(lines)


def declared_variables(model_description) -> list[dict[str, str]]:
    """The variables of an FMI 2.0 ``modelDescription.xml`` (its root element), as the page lists them."""
    variables = []
    for element in model_description.find("ModelVariables"):
        declared = element[0]
        variables.append({"name": element.get("name"), "causality": element.get("causality", "local"),
                          "variability": element.get("variability", "continuous"), "type": declared.tag,
                          "unit": declared.get("unit", ""), "start": declared.get("start", ""),
                          "min": declared.get("min", ""), "max": declared.get("max", ""),
                          "description": element.get("description", "")})
    return variables


def interface_variables(block) -> tuple[str, list[dict[str, str]]]:
    """The description and the variables of a block's FMU, from the model description its class writes."""
    from phantom_cosim.fmu.native.variables import block_slave

    root = block_slave(block.script, block.model).to_xml()
    return root.get("description", ""), declared_variables(root)


def fmu_reference() -> str:
    """Each FMU's variables, from the model description its build writes."""
    from phantom_cosim.fmu.build import BLOCKS

    lines = ["# FMU interfaces", "",
             "Written from each block's Python FMU class (`fmus/<block>/`) when the site is built: the "
             "variables of its FMI 2.0 `modelDescription.xml`, which the pythonfmu and the Python-free FMU "
             "share. The FMI 3.0 FMUs declare the same variables with each vector as one array "
             "(`q[1]`..`q[3]` as `q` of Dimension 3, the waypoint table as a 16 x 3 array); see "
             "[FMI 3.0 and Model Exchange](../fmi3-and-model-exchange.md).", ""]
    for block in BLOCKS:
        description, variables = interface_variables(block)
        lines += [f"## {block.model}", "", f"Component `{block.component}` of the shipped system; "
                  f"script `fmus/{block.script.parent.name}/{block.script.name}`.", "", description, "",
                  "| name | causality, variability | type | unit | start | range | description |",
                  "|---|---|---|---|---|---|---|"]
        for v in variables:
            bounds = f"[{v['min'] or '-inf'}, {v['max'] or 'inf'}]" if v["min"] or v["max"] else ""
            cells = [f"`{v['name']}`", f"{v['causality']}, {v['variability']}", v["type"], v["unit"], v["start"],
                     bounds, v["description"]]
            lines.append("| " + " | ".join(_cell(cell) for cell in cells) + " |")
        lines.append("")
    return "\n".join(lines)


GENERATED = {"reference/cli.md": cli_reference, "reference/fmus.md": fmu_reference}


def on_files(files, config):
    from mkdocs.structure.files import File

    for path, write in GENERATED.items():
        files.append(File.generated(config, path, content=write()))
    return files


def on_page_content(html, page, config, files):
    # The docstrings name code with Sphinx roles (:func:`simulate`), which the Google style leaves as text.
    return re.sub(r":(?:func|meth|mod|class|attr):(<code>)", r"\1", html)
