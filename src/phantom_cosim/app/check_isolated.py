"""`phantom-cosim check` with the candidate FMU in a child process: a crash or a hang of the FMU
fails the check it happened in, and the other checks are still made and reported."""

from __future__ import annotations

from pathlib import Path

from ..master.supervised import CALL_TIMEOUT, ChildFailed, supervised
from .check import Check, check_plan, run_plan


def _checks_in_child(send, fmu_path: Path, role: str, ssp: Path, interface_only: bool, first: int) -> None:
    plan = check_plan(fmu_path, role, ssp, interface_only)
    for index, check, loop in run_plan(plan, first, lambda index: send(("begin", index))):
        send(("done", check, loop))


def run_checks_isolated(fmu_path: Path, role: str, ssp: Path, interface_only: bool = False,
                        call_timeout: float = CALL_TIMEOUT) -> tuple[list[Check], dict]:
    """:func:`~phantom_cosim.app.check.run_checks` in a child process (see
    :mod:`phantom_cosim.master.supervised`): an FMU that ends the process or hangs in a call
    fails the check it was in, naming the signal or the time limit and the call; the checks
    after it go on in a new child."""
    names = [name for name, _ in check_plan(fmu_path, role, ssp, interface_only)]
    checks, loops = [], {}
    first = 0
    while first < len(names):
        current = first
        try:
            for message in supervised(_checks_in_child, (fmu_path, role, ssp, interface_only, first), call_timeout):
                if message[0] == "begin":
                    current = message[1]
                    continue
                _, check, loop = message
                checks.append(check)
                if loop is not None:
                    loops[loop[0]] = loop[1]
            break
        except ChildFailed as error:
            checks.append(Check(names[current], "fail", str(error)))
            first = current + 1
    return checks, loops
