"""Pacing an execution to the wall clock, and its deadline statistics."""

from __future__ import annotations

import math
import time
from array import array
from typing import Callable

import numpy as np

from .parameters import ParameterValueError

# From a thousand times slower than real time to a thousand times faster: slower, a millisecond
# step would wait more than a second (1e-12: for 30 years; 1e-300 overflows the clock); faster,
# no step can meet its deadline.
SLOWEST, FASTEST = 1e-3, 1e3


def check_factor(factor: float) -> float:
    """The real-time factor, or ParameterValueError when it is outside SLOWEST..FASTEST."""
    if not (math.isfinite(factor) and SLOWEST <= factor <= FASTEST):
        raise ParameterValueError(f"real-time factor {factor!r}: give a number from {SLOWEST:g} to {FASTEST:g}")
    return float(factor)


class RealTimePacer:
    """Starts each step at its deadline on the wall clock, ``factor`` times real time.

    Sleeps until shortly before a deadline, then waits on the clock for the rest. A step that
    can only start after its deadline starts at once and counts as late. ``stopped()`` true
    ends a wait early (a stop was requested).
    """

    SPIN = 1e-3  # busy-wait the last millisecond before a deadline: sleep wakes up too late
    SLICE = 0.1  # s: the longest sleep, so that a stop requested meanwhile is seen this soon

    def __init__(self, factor: float = 1.0, stopped: Callable[[], object] = lambda: False):
        self.factor = check_factor(factor)
        self.stopped = stopped
        self.origin_wall = None
        self.origin_time = 0.0
        self.start_error = array("d")  # actual start - deadline, per step (s)
        self.late = array("d")         # ready time - deadline, for the steps ready after it

    def begin(self, t: float) -> None:
        self.origin_wall = time.perf_counter()
        self.origin_time = t

    def wait_until(self, t: float, step_start: bool = True) -> bool:
        """Wait for the wall-clock deadline of simulated time t; for a step's start, record how
        close it was met (the end of a run is waited for, not counted). False when a stop ended
        the wait first."""
        deadline = self.origin_wall + (t - self.origin_time) / self.factor
        now = time.perf_counter()
        if now > deadline:
            if step_start:
                self.late.append(now - deadline)
        else:
            while deadline - now > 2 * self.SPIN:
                if self.stopped():
                    return False
                time.sleep(min(deadline - now - self.SPIN, self.SLICE))
                now = time.perf_counter()
            while time.perf_counter() < deadline:
                pass
            now = time.perf_counter()
        if step_start:
            self.start_error.append(now - deadline)
        return True

    def statistics(self) -> dict:
        errors = np.frombuffer(self.start_error, dtype=float)
        late = np.frombuffer(self.late, dtype=float)
        return {
            "factor": self.factor,
            "steps": int(len(errors)),
            "steps_late": int(len(late)),
            "worst_lateness_s": float(late.max()) if len(late) else 0.0,
            "start_jitter_p50_s": float(np.percentile(errors, 50)) if len(errors) else 0.0,
            "start_jitter_p99_s": float(np.percentile(errors, 99)) if len(errors) else 0.0,
        }
