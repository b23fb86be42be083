"""The options every benchmark takes: --quick (the same code path on tiny sizes, run by
tests/test_benchmarks.py so that no benchmark rots) and --build-dir (where the FMUs are built)."""

from __future__ import annotations

import argparse
from pathlib import Path

from phantom_cosim.fmu.build import DEFAULT_BUILD_DIR

QUICK_HELP = "the same measurements on tiny sizes, to check that the benchmark runs (its figures mean nothing)"


def benchmark_parser(doc: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=QUICK_HELP)
    parser.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR,
                        help="where the FMUs and the .ssp files are built when not up to date (default: build/)")
    return parser
