"""The population search of `phantom-cosim tune --method cmaes`: CMA-ES (the `cma` package,
Hansen's reference implementation) over the same bounded log-gains, cost and penalties as the
Nelder-Mead search.

Each generation's candidates are evaluated at once, every run of every candidate in one batch
for the executor, so a cluster of many workers is kept busy; Nelder-Mead proposes one point at a
time. With a seed the search is deterministic given its evaluations, so the checkpoint replays
it as it replays Nelder-Mead.
"""

from __future__ import annotations

import numpy as np

from .tune import GAIN_NAMES, LOG_LOWER, LOG_UPPER, Tuner
from .tune_cost import Evaluation

# The first step: e^0.7, about a doubling of each gain, as the Nelder-Mead simplex's.
INITIAL_SIGMA = 0.7
DEFAULT_SEED = 1  # of a search given no --seed


def default_population(workers: int) -> int:
    """CMA-ES's own choice for nine gains (4 + 3 ln 9 = 10), or one candidate per worker when
    there are more workers."""
    return max(4 + int(3 * np.log(len(GAIN_NAMES))), workers)


def check_budget(max_evaluations: int, population: int) -> None:
    """Refuse (ValueError) a search that cannot run a generation: a population below 2, or fewer
    evaluations than the start and one generation."""
    if population < 2:
        raise ValueError(f"a population of {population}: CMA-ES needs at least 2 candidates a generation")
    if max_evaluations < 1 + population:
        raise ValueError(f"--max-evaluations {max_evaluations} is less than the start and one generation of "
                         f"{population} candidates")


def run_cmaes(tuner: Tuner, max_evaluations: int, population: int, seed: int) -> Evaluation:
    """The start, then generations of ``population`` candidates until the next would pass
    ``max_evaluations`` (or CMA-ES stops by its own criteria); returns the best evaluation."""
    import cma

    check_budget(max_evaluations, population)
    options = {"bounds": [LOG_LOWER.tolist(), LOG_UPPER.tolist()], "popsize": population, "seed": seed,
               "verbose": -9, "verb_log": 0, "verb_disp": 0}
    start = np.zeros(len(GAIN_NAMES))
    strategy = cma.CMAEvolutionStrategy(start, INITIAL_SIGMA, options)
    # The start (the system's gains) counts as an evaluation, as the simplex's first vertex does.
    replaying = tuner.replaying
    tuner.record(tuner.search_evaluation(tuner.gains_of(start)), replaying)
    while not strategy.stop() and len(tuner.evaluations) + population <= max_evaluations:
        points = strategy.ask()
        stored = tuner.replays_left
        evaluations = tuner.search_evaluations([tuner.gains_of(point) for point in points])
        for k, evaluation in enumerate(evaluations):
            tuner.record(evaluation, replayed=k < stored)
        strategy.tell(points, [evaluation.cost for evaluation in evaluations])
    criteria = strategy.stop()
    tuner.stop_reason = (f"CMA-ES's own criteria ({', '.join(f'{name} = {value}' for name, value in criteria.items())})"
                         if criteria else
                         f"the budget: {len(tuner.evaluations)} evaluations done, and one more generation of "
                         f"{population} would pass --max-evaluations {max_evaluations}")
    return min(tuner.evaluations, key=lambda e: e.cost)
