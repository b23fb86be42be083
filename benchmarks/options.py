"""The options every benchmark takes: --quick (the same code path on tiny sizes, run by
tests/test_benchmarks.py so that no benchmark rots), --build-dir (where the FMUs are built) and
--record (what it prints, with the date, the command and the commit, written to
docs/figures/<benchmark>.md, which the documentation's speed page includes)."""

from __future__ import annotations

import argparse
import os
import platform
import re
import subprocess
import sys
from collections.abc import Callable
from datetime import datetime, timezone
from pathlib import Path

from phantom_cosim.fmu.build import DEFAULT_BUILD_DIR
from phantom_cosim.outputs import write_atomically

QUICK_HELP = "the same measurements on tiny sizes, to check that the benchmark runs (its figures mean nothing)"
CHECKOUT = Path(__file__).resolve().parent.parent
FIGURES_DIR = CHECKOUT / "docs" / "figures"


class _Tee:
    """Standard output that also keeps what it was given."""

    def __init__(self, stream):
        self.stream, self.parts = stream, []

    def write(self, text: str) -> int:
        self.parts.append(text)
        return self.stream.write(text)

    def __getattr__(self, name):
        return getattr(self.stream, name)


class _Recording:
    def __init__(self, target: Path):
        self.target, self.started = target, datetime.now(timezone.utc)
        self.arguments = [a for a in sys.argv[1:] if a != "--record" and not a.startswith("--record=")
                          and a != str(target)]
        self.output = _Tee(sys.stdout)
        sys.stdout = self.output

    def write(self) -> None:
        sys.stdout = self.output.stream
        command = " ".join(["python", f"benchmarks/{Path(sys.argv[0]).name}", *self.arguments])
        header = (f"Recorded {self.started:%Y-%m-%d %H:%M} UTC by `{command}` at commit {_commit()}, "
                  f"{os.cpu_count()} cores {platform.machine()}, Python {platform.python_version()}:")
        printed = "".join(self.output.parts).replace(f"{CHECKOUT}/", "")  # paths as the checkout names them
        write_atomically(self.target, f"{header}\n\n{as_markdown(printed)}")
        print(f"recorded in {self.target}")


_recording: _Recording | None = None
_TABLE_RULE = re.compile(r"\|(?:-+\|)+")


def as_markdown(printed: str) -> str:
    """What a benchmark printed, for a page: its Markdown tables (a header, a |---| rule, rows) as
    tables, every other line as it was, in text blocks."""
    lines, parts, text = printed.rstrip().splitlines(), [], []
    index = 0
    while index < len(lines):
        end = index
        while end < len(lines) and lines[end].startswith("|") and lines[end].endswith("|"):
            end += 1
        if end - index >= 2 and _TABLE_RULE.fullmatch(lines[index + 1]):
            if "\n".join(text).strip():
                parts.append("```text\n" + "\n".join(text).strip("\n") + "\n```")
            text = []
            parts.append("\n".join(lines[index:end]))
            index = end
        else:
            text.append(lines[index])
            index += 1
    if "\n".join(text).strip():
        parts.append("```text\n" + "\n".join(text).strip("\n") + "\n```")
    return "\n\n".join(parts) + "\n"


def _commit() -> str:
    def git(*arguments: str) -> str:
        return subprocess.run(["git", "-C", str(CHECKOUT), *arguments], capture_output=True, text=True).stdout.strip()

    changed = git("status", "--porcelain", "--untracked-files=no", "--", "src", "benchmarks", "fmus", "ssp")
    return (git("rev-parse", "--short", "HEAD") or "unknown") + (" with uncommitted changes" if changed else "")


class _BenchmarkParser(argparse.ArgumentParser):
    def parse_args(self, args=None, namespace=None):
        global _recording
        parsed = super().parse_args(args, namespace)
        if parsed.record:
            if parsed.quick:
                self.error("--record writes the figures the documentation shows; --quick figures mean nothing")
            _recording = _Recording(parsed.record)
        return parsed


def benchmark_parser(doc: str) -> argparse.ArgumentParser:
    parser = _BenchmarkParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=QUICK_HELP)
    parser.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR,
                        help="where the FMUs and the .ssp files are built when not up to date (default: build/)")
    parser.add_argument("--record", type=Path, nargs="?", const=FIGURES_DIR / f"{Path(sys.argv[0]).stem}.md",
                        metavar="FILE", help="also write what it prints, with the date, the command and the commit, "
                                             "to FILE (default: docs/figures/<benchmark>.md, which the "
                                             "documentation's speed page includes)")
    return parser


def run_benchmark(main: Callable[[], int | None]) -> int:
    """Run a benchmark's main; with --record, write what it printed once it has succeeded."""
    code = main() or 0
    if _recording is not None and code == 0:
        _recording.write()
    return code
