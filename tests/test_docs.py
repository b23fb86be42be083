"""The README and the documentation site: the site builds strictly with every page and reference,
and every code block of the README and of the pages runs as a reader would run it."""

import importlib.util
import os
import re
import shlex
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).resolve().parent.parent
DOCS = CHECKOUT / "docs"
PAGES = [CHECKOUT / "README.md", *sorted(p for p in DOCS.rglob("*.md") if "figures" not in p.parts)]
# A block's marks, on the line before it: <!-- not run: why -->, <!-- slow -->, <!-- needs: module -->,
# <!-- output --> (a text block: what the block before it printed).
BLOCK = re.compile(r"(?:^<!-- (?P<mark>[^>]*?) -->\n)?^```(?P<language>\w*)\n(?P<code>.*?)^```$", re.S | re.M)
RUN = {"python", "sh"}


def blocks(page: Path) -> list[dict]:
    return [{"mark": m["mark"] or "", "language": m["language"], "code": m["code"],
             "line": page.read_text()[:m.start("language")].count("\n") + 1} for m in BLOCK.finditer(page.read_text())]


def _shown_output(shown: str) -> str:
    """A pattern of what an output block shows: a line "..." stands for any lines left out, a
    "..." in a line for any text (a path)."""
    lines = []
    for line in shown.strip().splitlines():
        lines.append(r"(?:.*\n)*?" if line == "..." else re.escape(line).replace(re.escape("..."), ".*?") + r"\n")
    return "".join(lines)


def hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def needs_mkdocs():
    for module in ("mkdocs", "material", "mkdocstrings_handlers.python"):
        pytest.importorskip(module, reason="the docs extra (pip install -e '.[docs]') is not installed")


def test_the_readme_starts_with_the_two_commands_and_ci_runs_the_second():
    first = blocks(CHECKOUT / "README.md")[0]
    install_and_run, install_and_test = first["code"].splitlines()
    assert install_and_run == 'python3 -m pip install -e ".[cross]" && phantom-cosim run'
    ci = [line for line in (CHECKOUT / ".ci" / "run").read_text().splitlines() if line and not line.startswith("#")]
    assert ci[-1].endswith(install_and_test), ci  # .ci/run runs exactly the README's test command
    assert blocks(DOCS / "getting-started.md")[0]["code"] == first["code"]


def test_the_readme_links_only_to_files_that_exist():
    for target in re.findall(r"\]\(([^)#]+)\)", (CHECKOUT / "README.md").read_text()):
        if not target.startswith("http"):
            assert (CHECKOUT / target).exists(), target


def test_the_speed_page_shows_every_recorded_benchmark_and_nothing_else():
    spec = importlib.util.spec_from_file_location("record", CHECKOUT / "benchmarks" / "record.py")
    sys.path.insert(0, str(CHECKOUT / "benchmarks"))
    record = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(record)
    included = re.findall(r'^--8<-- "figures/(\w+)\.md"$', (DOCS / "speed.md").read_text(), re.M)
    assert sorted(included) == sorted(record.RECORDED)
    for name in included:  # each written by the benchmark's --record, as the header says
        header = (DOCS / "figures" / f"{name}.md").read_text().splitlines()[0]
        assert re.fullmatch(rf"Recorded 20\d\d-\d\d-\d\d \d\d:\d\d UTC by `python benchmarks/{name}\.py[^`]*` at "
                            r"commit [0-9a-f]{7,}.*:", header), (name, header)


def test_the_site_builds_strictly_with_every_page_and_reference(tmp_path):
    needs_mkdocs()
    site = tmp_path / "site"
    built = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
                           cwd=CHECKOUT, capture_output=True, text=True, timeout=300,
                           env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert built.returncode == 0, built.stderr[-3000:]
    import yaml

    config = yaml.safe_load((CHECKOUT / "mkdocs.yml").read_text())

    def pages(nav):
        for entry in nav:
            for value in entry.values():
                yield from pages(value) if isinstance(value, list) else [value]

    listed = list(pages(config["nav"]))
    written = {str(p.relative_to(DOCS)) for p in PAGES if p.parent != CHECKOUT} | set(hooks().GENERATED)
    assert sorted(listed) == sorted(written)  # every page in the navigation, and no page left out
    for page in listed:
        html = (site / page.replace("index.md", "").replace(".md", "/") / "index.html").read_text()
        assert "<article" in html and "</article>" in html, page

    from phantom_cosim import _PUBLIC
    from phantom_cosim.app.cli import make_parser

    api = (site / "reference" / "api" / "index.html").read_text()
    for name, module in _PUBLIC.items():  # every exported name has its own entry, from its docstring
        assert f'id="phantom_cosim.{module}.{name}"' in api, name
    for parameter in ("stop_time", "keep_rows", "observers", "model_exchange", "overrides"):
        assert re.search(rf"<code>{parameter}</code>\s*</td>", api), parameter  # a row of a parameter table
    cli = (site / "reference" / "cli" / "index.html").read_text()
    parser = make_parser()
    commands = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, command in commands.choices.items():
        assert f'<h2 id="{name}">' in cli, name
        for action in command._actions:
            for option in action.option_strings:
                assert f"<code>{option}" in cli or f", {option}" in cli, (name, option)
    fmus = (site / "reference" / "fmus" / "index.html").read_text()
    module = hooks()
    from phantom_cosim.fmu.build import BLOCKS

    for block in BLOCKS:
        for variable in module.interface_variables(block)[1]:
            assert f"<code>{variable['name']}</code>" in fmus, variable["name"]


def test_the_fmu_interface_page_declares_the_built_fmus_variables(fmus, native_fmus):
    from fmpy import read_model_description

    from phantom_cosim.fmu.build import BLOCKS

    module = hooks()
    for block in BLOCKS:
        _, page = module.interface_variables(block)
        for built in (fmus[block.component], native_fmus[block.component]):
            with zipfile.ZipFile(built) as archive:
                declared = module.declared_variables(ElementTree.fromstring(archive.read("modelDescription.xml")))
            # the Python-free FMU adds the Model Exchange locals (der(qd), integral) after the shared ones
            assert declared[:len(page)] == page, built
            assert all(v["causality"] == "local" for v in declared[len(page):]), built
            assert [v.name for v in read_model_description(str(built)).modelVariables][:len(page)] == \
                [v["name"] for v in page]


def _pages_with_runnable_blocks():
    for page in PAGES:
        found = [b for b in blocks(page) if b["language"] in RUN and not b["mark"].startswith("not run")]
        if found:
            slow = any(b["mark"] == "slow" for b in found)
            yield pytest.param(page, id=str(page.relative_to(CHECKOUT)), marks=[pytest.mark.slow] if slow else [])


def _reader_folder(tmp_path: Path, build: Path) -> dict[str, str]:
    """A folder laid out as the checkout a reader is in (its build the session's), and the
    environment in which `phantom-cosim`, `python` and `python3` are the checkout's."""
    (tmp_path / "build").symlink_to(build, target_is_directory=True)
    (tmp_path / "fmus").symlink_to(CHECKOUT / "fmus", target_is_directory=True)
    (tmp_path / "examples").mkdir()
    for script in (CHECKOUT / "examples").glob("*.py"):
        (tmp_path / "examples" / script.name).symlink_to(script)
    tools = tmp_path / ".tools"
    tools.mkdir()
    for name in ("python", "python3"):
        (tools / name).symlink_to(sys.executable)
    # the commands that build take the session's build folder, wherever the reader has gone
    (tools / "phantom-cosim").write_text(
        f'#!/bin/sh\ncase "$1" in run|sweep|tune|check|build) exec {shlex.quote(sys.executable)} -m phantom_cosim '
        f'"$@" --build-dir {shlex.quote(str(tmp_path / "build"))};; esac\n'
        f'exec {shlex.quote(sys.executable)} -m phantom_cosim "$@"\n')
    (tools / "phantom-cosim").chmod(0o755)
    return {**os.environ, "PATH": f"{tools}{os.pathsep}{os.environ['PATH']}",
            "PYTHONPATH": os.pathsep.join([str(CHECKOUT / "src"), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
            "MPLBACKEND": "Agg"}


@pytest.mark.parametrize("page", list(_pages_with_runnable_blocks()))
def test_every_code_block_of_the_page_runs(page, recorded_build, tmp_path):
    environment = _reader_folder(tmp_path, recorded_build)
    printed, folder, left_in = None, tmp_path, tmp_path / ".tools" / "folder"  # where a `cd` left the reader
    for block in blocks(page):
        where = f"{page.relative_to(CHECKOUT)}:{block['line']}"
        if block["mark"] == "output":
            assert printed is not None, f"{where}: an output block after no block that ran"
            assert re.fullmatch(_shown_output(block["code"]), printed.strip() + "\n"), \
                f"{where}: the page shows another output than the run's:\n{printed}"
            continue
        if block["language"] not in RUN or block["mark"].startswith("not run"):
            continue
        if block["mark"].startswith("needs: "):
            pytest.importorskip(block["mark"].removeprefix("needs: "))
        command = ([sys.executable, "-c", block["code"]] if block["language"] == "python"
                   else ["sh", "-e", "-c", f"{block['code']}\npwd > {shlex.quote(str(left_in))}"])
        completed = subprocess.run(command, cwd=folder, env=environment, capture_output=True, text=True,
                                   timeout=1200)
        assert completed.returncode == 0, f"{where}:\n{block['code']}\n{completed.stderr[-3000:]}"
        printed = completed.stdout
        if block["language"] == "sh":
            folder = Path(left_in.read_text().strip())
