"""A system's FMU instances connected for a run: the exchange of every component and their native
step plan, built once and kept with the instances (by an InstancePool) for the next run of the
same system.

Building the exchanges (ctypes buffers, value-reference layouts, the FMI functions looked up)
and the step plan costs about 0.6 ms, a third of a tuning run's master time; kept, a run of a
sweep or tuning worker resets the instances (fmi2Reset), sets its parameters and runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .exchange import Exchange, plan_transfers
from .step_plan import StepPlan

if TYPE_CHECKING:
    from .instances import FmuInstance
    from .ssp import System


class ConnectedInstances:
    """The instances of a system's components (initialized), with the exchanges that connect
    them through ``signals`` and, when every call can be made natively, their step plan."""

    def __init__(self, system: System, instances: dict[str, FmuInstance], column_of: dict, signals: np.ndarray,
                 timing: dict | None, exact: dict[int, object]):
        self.instances = instances
        self.signals = signals
        transfers = plan_transfers(system, column_of)
        self.exchanges = [Exchange(instances[name], signals, column_of, transfers[name], timing, exact)
                          for name in system.order]
        self.exchange_plan = ([(e.name, action) for e in self.exchanges for action in e.actions("early")]
                              + [(e.name, action) for e in self.exchanges for action in e.actions("late")])
        self.step_plan = StepPlan.of(self.exchange_plan, self.exchanges, signals)
        # Kept for another run only when the signal vector holds all there is between the FMUs
        # (no exact values beside it) and the calls are the plain, untimed ones of a step plan.
        self.reusable = self.step_plan is not None and not exact

    def release_overrides(self) -> None:
        """Every input an execution held against its connection follows the connection again."""
        for exchange in self.exchanges:
            for writes in exchange.writes.values():
                for write in writes:
                    write.held.clear()

