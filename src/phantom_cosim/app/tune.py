"""The search of a tuning: the controller gains by scipy.optimize, each cost evaluation a set of runs.

The cost of a gain set is :mod:`.tune_cost`'s; the evaluations go to :mod:`.tune_checkpoint` as they finish.

The search starts from the system's gains (the controller's parameter set: the report's in
this project's .ssp) and runs Nelder-Mead on the logarithm of the nine gains relative to them,
bounded to [1/10, 20] times those values, and Kd to [1, 20]: with Kd free to fall, the search
lowered it to cut the torque spikes at the corners and left the loop ringing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from ..model import LinePath
from ..naming import element_names
from .runs import Executor
from .tune_checkpoint import CheckpointError, TuningCheckpoint
from .tune_cost import Evaluation, trajectory_cost

GAIN_NAMES = [f"controller.{element}" for gain in ("Kp", "Ki", "Kd") for element in element_names(gain)]
LOG_LOWER = np.log(np.array([0.1] * 6 + [1.0] * 3))
LOG_UPPER = np.log(np.array([20.0] * 9))
TUNING_SETTLE_TIME = 0.5  # s simulated after each trajectory's end

# Tuning and held-out trajectories (m), all inside the workspace in front of the device. Two
# tuning paths turn back on themselves: a reversal is the sharpest corner the planner makes
# (the velocity jumps by twice the speed), so torque kept inside the limits there stays inside
# them on other paths.
DEFAULT_TUNING = [
    [(-0.04, 0.0, 0.04), (0.04, 0.0, 0.04), (0.04, 0.05, 0.04), (-0.04, 0.05, 0.04)],
    [(0.0, -0.02, 0.04), (0.0, 0.04, 0.04), (0.0, -0.02, 0.04)],
    [(-0.04, 0.02, 0.02), (0.04, 0.02, 0.07), (-0.04, 0.02, 0.02)],
]
DEFAULT_VALIDATION = [(0.03, 0.03, 0.02), (-0.05, -0.01, 0.05), (0.0, 0.06, 0.07), (0.04, 0.0, 0.03)]
TUNING_SPEED = 0.1


def _case(gains: np.ndarray, waypoints, speed: float) -> dict:
    return {**dict(zip(GAIN_NAMES, map(float, gains))), "waypoints": [list(p) for p in waypoints],
            "speed": speed}


def check_tuning(ssp: Path, trajectories, validation, speed: float) -> None:
    """Refuse, before any run, a search that could only fail: a trajectory (tuning or
    validation) the planner cannot hold or the plant cannot reach, at this speed, or gains the
    search cannot start from (ScenarioError naming which trajectory or gain)."""
    from ..master.parameters import resolve_parameters
    from ..master.ssp import load_system
    from .roles import require_roles
    from .scenario import ScenarioError, task_of, waypoint_parameters

    if not trajectories:
        raise ScenarioError("no tuning trajectory given")
    with load_system(ssp) as system:
        require_roles(system, "tuning")
        task = task_of(system, resolve_parameters(system))
    if task is None:
        raise ScenarioError(f"{Path(ssp).name} has no planner and plant whose gains could be tuned")
    _, _, robot, limits = task
    named = [(f"tuning trajectory {i + 1}", w) for i, w in enumerate(trajectories)] + [("validation trajectory",
                                                                                     validation)]
    for label, waypoints in named:
        try:
            waypoint_parameters(waypoints, speed, robot, limits)
        except ScenarioError as error:
            raise ScenarioError(f"{label}: {error}") from None
    system_gains(ssp)


def system_gains(ssp: Path) -> np.ndarray:
    """The gains the system's controller runs with (its parameter set, else its FMU's start
    values), in GAIN_NAMES' order: where the search starts. A gain missing, or not above 0 (the
    search scales the gains, so it could never leave 0), is refused (ScenarioError)."""
    from ..master.parameters import parameter_values, resolve_parameters
    from ..master.ssp import load_system
    from .scenario import ScenarioError

    with load_system(ssp) as system:
        values = parameter_values(system, resolve_parameters(system))
    controller = values.get("controller", {})
    gains = []
    for name in GAIN_NAMES:
        value = controller.get(name.split(".", 1)[1])
        if value is None:
            raise ScenarioError(f"{Path(ssp).name}: the controller has no parameter {name} to tune")
        if not value > 0:
            raise ScenarioError(f"{Path(ssp).name}: {name} = {value:g}; the search scales the gains from the "
                                "system's, so each must be above 0 to start from")
        gains.append(float(value))
    return np.array(gains)


def stop_time_of(trajectories, speed: float) -> float:
    return max(LinePath(w, speed).end_time for w in trajectories) + TUNING_SETTLE_TIME


class Tuner:
    def __init__(self, ssp: Path, executor: Executor, trajectories=DEFAULT_TUNING, speed=TUNING_SPEED,
                 step: float | None = None, on_evaluation: Callable[[float, float], None] | None = None,
                 checkpoint: TuningCheckpoint | None = None, variations: list[dict] | None = None):
        self.ssp, self.executor = Path(ssp), executor
        self.trajectories, self.speed, self.step = trajectories, speed, step
        self.variations = variations or [{}]  # parameter cases (plant variations) the cost averages over
        self.evaluations: list[Evaluation] = []
        self.on_evaluation = on_evaluation  # called with (cost, best cost so far)
        self.checkpoint = checkpoint
        self.replayed = 0  # evaluations taken from the checkpoint instead of run
        self._known: dict[tuple[bytes, str], Evaluation] = {}  # (gains, the runs) -> their evaluation
        self.start = system_gains(self.ssp)
        self.stop_reason = ""  # why the search ended, once it has

    def gains_of(self, log_ratio: np.ndarray) -> np.ndarray:
        """The gains at a point of the search space: the log of their ratio to the start, bounded."""
        return self.start * np.exp(np.clip(log_ratio, LOG_LOWER, LOG_UPPER))

    @property
    def replays_left(self) -> int:
        """How many of the next search evaluations come from the checkpoint."""
        return len(self.checkpoint.replay) - self.replayed if self.checkpoint is not None else 0

    @property
    def replaying(self) -> bool:
        return self.replays_left > 0

    def search_evaluation(self, gains: np.ndarray) -> Evaluation:
        """The tuning trajectories' evaluation of ``gains``; see :meth:`search_evaluations`."""
        return self.search_evaluations([gains])[0]

    def search_evaluations(self, candidates: list[np.ndarray]) -> list[Evaluation]:
        """The evaluations of ``candidates``, in order: the checkpoint's next ones while it has
        them (each must be of the same gains), the others run at once (all their runs in one
        batch for the executor) and checkpointed."""
        stored = []
        while self.replaying and len(stored) < len(candidates):
            evaluation = self.checkpoint.replay[self.replayed]
            if not np.array_equal(evaluation.gains, candidates[len(stored)]):
                raise CheckpointError(f"{self.checkpoint.path}: evaluation {self.replayed + 1} is of other gains "
                                      "than this search asks for: it is not this tuning's checkpoint")
            self.replayed += 1
            stored.append(evaluation)
        fresh = self.evaluate_many(candidates[len(stored):]) if len(stored) < len(candidates) else []
        if self.checkpoint is not None:
            for evaluation in fresh:
                self.checkpoint.record(evaluation)
        return stored + fresh

    def evaluate(self, gains: np.ndarray, trajectories=None) -> Evaluation:
        return self.evaluate_many([gains], trajectories)[0]

    def evaluate_many(self, candidates: list[np.ndarray], trajectories=None) -> list[Evaluation]:
        """Each candidate's mean cost over the tuning trajectories and plant variations (over
        ``trajectories`` on the nominal plant, when given); every run of every candidate goes to
        the executor at once, so a population keeps as many workers busy as it has runs. A run
        is deterministic, so gains evaluated before on the same runs are not run again (the
        start: the check before the search, the search's first point, the held-out comparison)."""
        variations = self.variations if trajectories is None else [{}]
        trajectories = self.trajectories if trajectories is None else trajectories
        runs = [(w, variation) for w in trajectories for variation in variations]
        which = json.dumps([runs, self.speed, self.step])
        keys = [(np.asarray(gains, dtype=float).tobytes(), which) for gains in candidates]
        missing = list({key: gains for key, gains in zip(keys, candidates) if key not in self._known}.items())
        cases = {i * len(runs) + j: {**_case(gains, w, self.speed), **variation}
                 for i, (_, gains) in enumerate(missing) for j, (w, variation) in enumerate(runs)}
        rows = dict(self.executor.map(self.ssp, cases, stop_time_of(trajectories, self.speed), self.step)) \
            if cases else {}
        for i, (key, gains) in enumerate(missing):
            ordered = [rows[i * len(runs) + j] for j in range(len(runs))]
            self._known[key] = Evaluation(np.array(gains), float(np.mean([trajectory_cost(r) for r in ordered])),
                                          ordered)
        return [self._known[key] for key in keys]

    def record(self, evaluation: Evaluation, replayed: bool) -> None:
        """One evaluation of the search, for its progress and its result."""
        self.evaluations.append(evaluation)
        if self.on_evaluation is not None and not replayed:
            self.on_evaluation(evaluation.cost, min(e.cost for e in self.evaluations))

    def _objective(self, log_ratio: np.ndarray) -> float:
        replaying = self.replaying
        evaluation = self.search_evaluation(self.gains_of(log_ratio))
        self.record(evaluation, replaying)
        return evaluation.cost

    def run(self, max_evaluations: int = 150) -> Evaluation:
        from scipy.optimize import minimize

        result = minimize(self._objective, np.zeros(len(GAIN_NAMES)), method="Nelder-Mead",
                          options={"maxfev": max_evaluations, "xatol": 1e-3, "fatol": 1e-4,
                                   "initial_simplex": _initial_simplex(len(GAIN_NAMES))})
        self.stop_reason = (f"the budget of {max_evaluations} evaluations (--max-evaluations)" if result.status == 1
                            else f"Nelder-Mead converged ({result.message.rstrip('.')}: the simplex within 1e-3 "
                                 "in the log-gains and 1e-4 in cost)" if result.success
                            else f"Nelder-Mead: {result.message}")
        return min(self.evaluations, key=lambda e: e.cost)

    def bound_reached(self, gains: np.ndarray) -> dict[str, str]:
        """The gains on a bound of the search (a search held there may have wanted to go further),
        each with the bound: 'lower bound (1x the start)' or 'upper bound (20x the start)'."""
        ratios = np.log(np.asarray(gains, dtype=float) / self.start)
        reached = {}
        for name, ratio, low, high in zip(GAIN_NAMES, ratios, LOG_LOWER, LOG_UPPER):
            for side, bound in (("lower", low), ("upper", high)):
                if abs(ratio - bound) <= 1e-9:
                    reached[name] = f"{side} bound ({np.exp(bound):g}x the start)"
        return reached


def check_start_runs(tuner: Tuner, validation) -> None:
    """Refuse a search whose starting point does not run: the system's gains on every tuning
    trajectory and plant variation, and on the validation trajectory (a speed or a step far off,
    or a variation the arm cannot follow, makes runs fail, and the search would only wander among
    failures)."""
    from .scenario import ScenarioError

    labels = [f"tuning trajectory {j + 1}" + (f" with {_described(variation)}" if variation else "")
              for j in range(len(tuner.trajectories)) for variation in tuner.variations]
    runs = list(zip(labels, tuner.evaluate_many([tuner.start])[0].rows))
    runs.append(("the validation trajectory", tuner.evaluate(tuner.start, [validation]).rows[0]))
    for which, row in runs:
        if row["status"] != "ok":
            step = "the .ssp's" if tuner.step is None else f"{tuner.step:g} s"
            raise ScenarioError(f"with the system's gains the run of {which} fails ({row['error']}): a search "
                                f"cannot start there; check the speed ({tuner.speed:g} m/s), the step ({step}) "
                                "and the variations")


def _described(variation: dict) -> str:
    return ", ".join(f"{name} = {value:g}" if isinstance(value, float) else f"{name} = {value}"
                     for name, value in variation.items())


def _initial_simplex(n: int, spread: float = 0.7) -> np.ndarray:
    """The start and n vertices each doubling one gain (log step 0.7)."""
    return np.vstack([np.zeros(n), spread * np.eye(n)])
