"""The two searches of `phantom-cosim tune` side by side, their throughput on Dask, and what a
larger cluster would give (a projection, said to be one).

    python benchmarks/bench_tune.py [--evaluations 300] [--quick]

(1) Search quality: Nelder-Mead and CMA-ES (population 10, seed 1) on the Python-free FMUs, 2
workers, the best cost after 50, 100, 150, ... evaluations and the wall time to get there.
(2) Throughput: evaluations per second for 1 and 2 workers, and 4 on this 2-core machine
(oversubscribed, labelled so), for both searches and both FMU flavours, cluster start excluded.
(3) Dask's cost per task: empty tasks on 2 workers, and Python-free runs in tasks of 1 and 8.
(4) A projection for 16 and 64 workers from the measured time of one run and Dask's cost per
task: Nelder-Mead evaluates one point at a time (its three runs in parallel at most), CMA-ES a
generation of max(10, workers) candidates at once. Configurations alternate within each part.
--quick: one cluster of 1 worker for every part, CMA-ES at its smallest population (2) and the
fewest evaluations it takes (3), tuning trajectories run at 1 m/s (runs of 0.7 s), 5 empty tasks
and 2 runs of 0.05 s in (3), one repeat.
"""

from __future__ import annotations

import math
import platform
import statistics
import time
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from datetime import date

from options import benchmark_parser, run_benchmark

from phantom_cosim.app.population import default_population, run_cmaes
from phantom_cosim.app.runs import Executor
from phantom_cosim.app.tune import DEFAULT_TUNING, TUNING_SPEED, Tuner, _case, stop_time_of, system_gains
from phantom_cosim.fmu.build import NATIVE_SSP_NAME, SSP_NAME, build_all

FLAVOURS = {"pythonfmu": SSP_NAME, "native": NATIVE_SSP_NAME}


@dataclass(frozen=True)
class Sizes:
    speed: float  # m/s along the tuning trajectories: the length of every tuning run
    quality_workers: int  # part (1)
    quality_population: int
    workers: tuple[int, ...]  # part (2)
    budget: dict[str, tuple[int, int]]  # part (2): each flavour's (Nelder-Mead, CMA-ES: the start + generations)
    population: int  # part (2)'s CMA-ES
    task_workers: int  # part (3)
    empty_tasks: int
    runs: int
    run_stop: float | None  # s of part (3)'s runs; None: a tuning run's


SIZES = {"full": Sizes(TUNING_SPEED, 2, 10, (1, 2, 4), {"pythonfmu": (6, 9), "native": (30, 33)}, 8,
                       2, 400, 48, None),
         "quick": Sizes(1.0, 1, 2, (1,), {"pythonfmu": (2, 3), "native": (2, 3)}, 2, 1, 5, 2, 0.05)}
QUICK_EVALUATIONS = 3  # the start and one generation of 2, the fewest CMA-ES takes


class Clusters:
    """The Dask clusters of the parts: a new one each time (each part and worker count measured
    on a cluster of its own), or with ``shared`` one per worker count kept for every part
    (--quick: a cluster start costs seconds)."""

    def __init__(self, shared: bool):
        self.shared = shared
        self._kept: dict[int, Executor] = {}
        self._closing = ExitStack()

    @contextmanager
    def of(self, workers: int):
        if not self.shared:
            with Executor(workers) as executor:
                yield executor
        else:
            if workers not in self._kept:
                self._kept[workers] = self._closing.enter_context(Executor(workers))
            yield self._kept[workers]

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self._closing.close()


class Clock:
    """The best cost and the wall time at each evaluation of a search."""

    def __init__(self):
        self.start = time.perf_counter()
        self.points: list[tuple[float, float]] = []  # (seconds, best cost so far)

    def __call__(self, cost: float, best: float) -> None:
        self.points.append((time.perf_counter() - self.start, best))


def search(ssp, executor, method: str, evaluations: int, population: int, speed: float) -> Clock:
    clock = Clock()
    tuner = Tuner(ssp, executor, DEFAULT_TUNING, speed, on_evaluation=clock)
    if method == "cmaes":
        run_cmaes(tuner, evaluations, population, seed=1)
    else:
        tuner.run(evaluations)
    return clock


def quality(ssp, evaluations: int, clusters: Clusters, sizes: Sizes) -> None:
    workers, population = sizes.quality_workers, sizes.quality_population
    with clusters.of(workers) as executor:
        clocks = {method: search(ssp, executor, method, evaluations, population, sizes.speed)
                  for method in ("nelder-mead", "cmaes")}
    spacing = 50 if evaluations >= 100 else 5 if evaluations >= 5 else 1
    marks = list(range(spacing, evaluations + 1, spacing))
    print(f"\n(1) best cost after n evaluations (wall s), Python-free FMUs, {workers} worker{plural(workers)}, "
          f"{evaluations} evaluations:")
    print("| search | " + " | ".join(f"n = {m}" for m in marks) + " |")
    print("|---" * (len(marks) + 1) + "|")
    for method, clock in clocks.items():
        cells = []
        for mark in marks:
            if mark <= len(clock.points):
                seconds, best = clock.points[mark - 1]
                cells.append(f"{best:.3f} ({seconds:.1f} s)")
            else:
                cells.append("-")
        print(f"| {method} | " + " | ".join(cells) + " |")


def plural(workers: int) -> str:
    return "s" if workers > 1 else ""


def throughput(ssps: dict, clusters: Clusters, sizes: Sizes) -> dict:
    rates = {}
    for count in sizes.workers:
        with clusters.of(count) as executor:
            for flavour, ssp in ssps.items():
                for method, evaluations in zip(("nelder-mead", "cmaes"), sizes.budget[flavour]):
                    clock = search(ssp, executor, method, evaluations, sizes.population, sizes.speed)
                    rates[(flavour, method, count)] = len(clock.points) / clock.points[-1][0]
    print(f"\n(2) evaluations per second (3 runs each; cluster start excluded; CMA-ES population {sizes.population}):")
    print("| FMUs | search | " + " | ".join(f"{c} worker{plural(c)}" + (" (oversubscribed: 2 cores)"
                                                                       if c > 2 else "") for c in sizes.workers) + " |")
    print("|---|---" + "|---" * len(sizes.workers) + "|")
    for flavour in ssps:
        for method in ("nelder-mead", "cmaes"):
            cells = [f"{rates[(flavour, method, c)]:.2f}" for c in sizes.workers]
            print(f"| {flavour} | {method} | " + " | ".join(cells) + " |")
    return rates


def _empty() -> None:
    return None


def task_cost(native_ssp, repeats: int, clusters: Clusters, sizes: Sizes) -> tuple[float, dict]:
    """Seconds of Dask per task (empty tasks on 2 workers), and the wall of short runs in
    tasks of 1, of 8 and of the automatic size."""
    empty_tasks, runs, workers = sizes.empty_tasks, sizes.runs, sizes.task_workers
    start = system_gains(native_ssp)
    cases = {i: _case(start, DEFAULT_TUNING[i % 3], sizes.speed) for i in range(runs)}
    stop = sizes.run_stop or stop_time_of(DEFAULT_TUNING, sizes.speed)
    walls, batched = [], {1: [], 8: [], None: []}
    with clusters.of(workers) as executor:
        executor.client.submit(_empty).result()
        for _ in range(repeats):
            start = time.perf_counter()
            executor.client.gather(executor.client.map(lambda i: _empty(), range(empty_tasks), pure=False))
            walls.append((time.perf_counter() - start) / empty_tasks)
        list(executor.map(native_ssp, cases, stop, None))  # the FMUs unpacked on every worker
        for _ in range(repeats):
            for batch in batched:
                executor.batch = batch
                start = time.perf_counter()
                list(executor.map(native_ssp, cases, stop, None))
                batched[batch].append(time.perf_counter() - start)
    per_task = statistics.median(walls)
    print(f"\n(3) Dask: {per_task * 1e3:.2f} ms per empty task on {workers} worker{plural(workers)} "
          f"({empty_tasks} tasks, median of "
          f"{repeats}); {runs} Python-free runs: {statistics.median(batched[1]):.2f} s in tasks of 1, "
          f"{statistics.median(batched[8]):.2f} s in tasks of 8, {statistics.median(batched[None]):.2f} s in "
          "automatic batches")
    return per_task, {batch: statistics.median(v) for batch, v in batched.items()}


def projection(rates: dict, per_task: float, sizes: Sizes) -> None:
    """From the measured time of one run on one worker, Dask's cost per task included (r, from
    the 1-worker CMA-ES rate): Nelder-Mead's three runs of a point in parallel at most, CMA-ES's
    generation of max(10, W) candidates spread over the W workers. The first column is the
    measured worker count of part (2) up to this machine's 2 cores."""
    runs = len(DEFAULT_TUNING)
    measured = min(2, max(sizes.workers))
    print("\n(4) PROJECTION, not a measurement: evaluations per second on W workers from r, one run's time on "
          "one worker here (from the measured 1-worker CMA-ES rate, Dask's cost per task included), assuming "
          f"every worker as fast and a scheduler that keeps up; the W = {measured} column is set against the "
          "measurement")
    print(f"| FMUs | r (s) | search | W = {measured} (measured) | W = 16 | W = 64 | tasks/s asked of the scheduler at "
          "W = 64 |")
    print("|---|---|---|---|---|---|---|")
    for flavour in FLAVOURS:
        r = 1.0 / (rates[(flavour, "cmaes", 1)] * runs)
        for method in ("nelder-mead", "cmaes"):
            cells = []
            for workers in (measured, 16, 64):
                if method == "nelder-mead":
                    rate = 1.0 / (math.ceil(runs / min(workers, runs)) * r)
                else:
                    population = default_population(workers) if workers > measured else sizes.population
                    rate = population / (math.ceil(population * runs / workers) * r)
                cells.append(f"{rate:.1f}")
            cells[0] += f" ({rates[(flavour, method, measured)]:.1f})"
            load = (min(64, runs) if method == "nelder-mead" else 64) / r
            print(f"| {flavour} | {r:.3f} | {method} | " + " | ".join(cells) + f" | {load:.0f} |")
    print(f"Dask's scheduler spends about {per_task * 1e3:.1f} ms per task here: past a few hundred tasks per "
          "second give each task several runs (--batch).")


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--evaluations", type=int, default=300,
                        help=f"of each search in part (1) ({QUICK_EVALUATIONS} with --quick)")
    parser.add_argument("--repeats", type=int, default=3, help="(1 with --quick)")
    args = parser.parse_args()
    if args.quick:
        args.evaluations, args.repeats = QUICK_EVALUATIONS, 1
    sizes = SIZES["quick" if args.quick else "full"]
    build_all(args.build_dir, force=False)
    ssps = {flavour: args.build_dir / name for flavour, name in FLAVOURS.items()}
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {date.today()}")
    with Clusters(shared=args.quick) as clusters:
        quality(ssps["native"], args.evaluations, clusters, sizes)
        rates = throughput(ssps, clusters, sizes)
        per_task, _ = task_cost(ssps["native"], args.repeats, clusters, sizes)
    projection(rates, per_task, sizes)


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
