"""Pacing an execution to the wall clock, and its deadline statistics."""

from __future__ import annotations

import math
import time
from array import array

import numpy as np

from .parameters import ParameterValueError


class RealTimePacer:
    """Starts each step at its deadline on the wall clock, ``factor`` times real time.

    Sleeps until shortly before a deadline, then waits on the clock for the rest. A step that
    can only start after its deadline starts at once and counts as late.
    """

    SPIN = 1e-3  # busy-wait the last millisecond before a deadline: sleep wakes up too late

    def __init__(self, factor: float = 1.0):
        if not (math.isfinite(factor) and factor > 0.0):
            raise ParameterValueError(f"real-time factor {factor!r} must be a finite number > 0")
        self.factor = float(factor)
        self.origin_wall = None
        self.origin_time = 0.0
        self.start_error = array("d")  # actual start - deadline, per step (s)
        self.late = array("d")         # ready time - deadline, for the steps ready after it

    def begin(self, t: float) -> None:
        self.origin_wall = time.perf_counter()
        self.origin_time = t

    def wait_until(self, t: float, step_start: bool = True) -> None:
        """Wait for the wall-clock deadline of simulated time t; for a step's start, record how
        close it was met (the end of a run is waited for, not counted)."""
        deadline = self.origin_wall + (t - self.origin_time) / self.factor
        now = time.perf_counter()
        if now > deadline:
            if step_start:
                self.late.append(now - deadline)
        else:
            if deadline - now > 2 * self.SPIN:
                time.sleep(deadline - now - self.SPIN)
            while time.perf_counter() < deadline:
                pass
            now = time.perf_counter()
        if step_start:
            self.start_error.append(now - deadline)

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
