"""Independent runs of the .ssp, one row of metrics each, executed serially or on Dask.

A case is a dict of ``component.variable`` overrides (optionally with waypoints and a speed);
each case runs in a worker process (all the FMUs of a process share one Python interpreter,
so a worker runs one case at a time) and gives one row of metrics. Rows do not depend on
where or in which order the cases ran. Sweeps and tuning are built on this.
"""

from __future__ import annotations

import logging
import math
import sys
import threading
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Iterable, Iterator

from ..cache import file_digest, stored
from ..master.instances import InstancePool
from ..master.parameters import ParameterValueError
from ..master.results import SimulationError
from ..master.run import run_system
from ..master.ssp import SystemDescriptionError, load_system
from .local_cluster import signals_held_back
from .metrics import compute_metrics
from .scenario import ScenarioError, stop_time_for, task_values

AXES = ("x", "y", "z")
STATUSES = ("ok", "refused", "failed")


class WorkersLost(RuntimeError):
    """The Dask cluster lost every worker (or its scheduler) before all runs finished."""


class ClusterStartFailed(RuntimeError):
    """The local Dask cluster's worker processes did not start."""


class SchedulerUnreachable(RuntimeError):
    """No Dask scheduler answered at the address given."""


SCHEDULER_TIMEOUT = 10.0  # s to reach a --scheduler (Dask's own default is 30 s)
# s without a finished run after which the runs stop: a worker stopped (SIGSTOP) or hung, or
# every worker of a --scheduler gone, would otherwise keep a sweep waiting for ever.
STALL_TIMEOUT = 600.0
STALL_POLL = 0.1  # s at most between two looks at the stall timeout while waiting for a run


# -- one run ------------------------------------------------------------------------------

def case_values(system, case: dict) -> dict[str, dict[str, object]]:
    """Parameter values of a case: ``component.variable`` overrides and optionally a task as
    ``waypoints`` and ``speed``."""
    case = dict(case)
    return task_values(system, case, case.pop("waypoints", None), case.pop("speed", None))


# The FMU instances of this process's runs, reset between them: a worker loads each FMU once.
RUN_POOL = InstancePool()


def run_cases(ssp, cases: Iterable[dict], stop_time: float | None = None,
              step: float | None = None) -> Iterator[dict]:
    """Simulate each case; yields its row (metrics, or the error that stopped it). The .ssp is
    read once for all of them: a run changes nothing in its system."""
    try:
        system = load_system(ssp)
    except SystemDescriptionError as error:
        for _ in cases:
            yield refused_row(str(error))
        return
    with system:
        for case in cases:
            yield _run_case(system, case, stop_time, step)


def refused_row(error: str) -> dict:
    """The row of a case refused before it ran (its parameters, its task or its system)."""
    return {"status": "refused", "error": error} | flatten_metrics(None)


def _run_case(system, case: dict, stop_time: float | None, step: float | None) -> dict:
    try:
        values = case_values(system, case)
        # Without a stop time each case follows its own task (its speed and waypoints).
        result = run_system(system, values, stop_time=stop_time_for(system, values, stop_time, step), step=step,
                            pool=RUN_POOL)
        metrics, row = compute_metrics(result), {"status": "ok", "error": ""}
    except SimulationError as error:
        metrics, row = compute_metrics(error.result), {"status": "failed", "error": str(error)}
    except (ParameterValueError, ScenarioError, SystemDescriptionError) as error:
        return refused_row(str(error))
    return row | flatten_metrics(metrics)


def run_batch_from_bytes(ssp_bytes: bytes, batch: list[tuple[int, dict]], stop_time,
                         step) -> tuple[list[tuple[int, dict]], float]:
    """:func:`run_cases` of each (index, case) on a worker that may not see the client's files:
    the .ssp travels as bytes, into the worker's cache, written once per content. Several runs
    in one task keep short runs from spending their time in Dask's scheduling. Returns the rows
    and the seconds the runs took on the worker."""
    ssp = stored(ssp_bytes, ".ssp")
    start = time.perf_counter()
    rows = list(zip([index for index, _ in batch], run_cases(ssp, [case for _, case in batch], stop_time, step)))
    return rows, time.perf_counter() - start


# An automatic batch holds about this long of runs: some 50 times Dask's cost per task (about
# 2 ms measured by benchmarks/bench_tune.py), so scheduling takes some 2 % of the time.
TASK_SECONDS = 0.1
MAX_BATCH = 64


def automatic_batch(run_seconds: float, remaining: int, workers: int) -> int:
    """Runs per task for the rest of a map, from the measured time of one run: enough for a task
    to last TASK_SECONDS, but at least two tasks per worker left, so none waits idle at the end."""
    wanted = math.ceil(TASK_SECONDS / max(run_seconds, 1e-6))
    balanced = max(1, remaining // (2 * max(workers, 1)))
    return max(1, min(wanted, balanced, MAX_BATCH))


METRIC_COLUMNS = (["completion_time_s", "trajectory_end_time_s"]
                  + [f"error_mean_{a}_m" for a in AXES] + [f"error_mean_abs_{a}_m" for a in AXES]
                  + [f"error_max_abs_{a}_m" for a in AXES] + [f"tau_peak_{j}_Nm" for j in (1, 2, 3)]
                  + [f"tau_limit_{j}_Nm" for j in (1, 2, 3)]
                  + ["tau_limit_exceeded", "joint_limit_margin_min_rad", "complete"])


def _the_bytes(data: bytes) -> bytes:
    return data


def flatten_metrics(metrics: dict | None) -> dict:
    row = {name: "" for name in METRIC_COLUMNS}
    if not metrics or "error_mean_m" not in metrics:
        return row
    for key, label in (("error_mean_m", "error_mean"), ("error_mean_abs_m", "error_mean_abs"),
                       ("error_max_abs_m", "error_max_abs")):
        for axis, value in zip(AXES, metrics[key]):
            row[f"{label}_{axis}_m"] = value
    for joint, peak, limit in zip((1, 2, 3), metrics["tau_peak_abs_Nm"], metrics["tau_limit_Nm"]):
        row[f"tau_peak_{joint}_Nm"], row[f"tau_limit_{joint}_Nm"] = peak, limit
    row["completion_time_s"] = "" if metrics["completion_time_s"] is None else metrics["completion_time_s"]
    row["trajectory_end_time_s"] = ("" if metrics["trajectory_end_time_s"] is None
                                    else metrics["trajectory_end_time_s"])
    row["tau_limit_exceeded"] = any(metrics["tau_limit_exceeded"])
    row["joint_limit_margin_min_rad"] = metrics["joint_limit_margin_min_rad"]
    row["complete"] = metrics["complete"]
    return row


# -- executing many runs ------------------------------------------------------------------

# Seconds a cancelled task's wait may take to end before it is given up (a stopped worker can hold it).
CANCEL_GRACE = 5.0


class Executor:
    """Runs cases serially in this process (workers=0) or on Dask (a LocalCluster of worker
    processes, or an existing scheduler)."""

    def __init__(self, workers: int = 0, scheduler: str | None = None, batch: int | None = None,
                 stall_timeout: float = STALL_TIMEOUT):
        if batch is not None and batch < 1:
            raise ValueError(f"batch {batch}: a task carries at least one run")
        if not stall_timeout > 0:
            raise ValueError(f"stall timeout {stall_timeout!r} s: give a time > 0")
        self.batch = batch  # runs per Dask task; None: chosen from the first runs' times
        self.stall_timeout = stall_timeout
        self.client = None
        self.cluster = None
        self._on_cluster: dict[str, object] = {}  # .ssp content's digest -> the future of its bytes
        self._quiet = ExitStack()
        if scheduler is not None or workers > 0:
            try:
                self._start_dask(workers, scheduler)
            except BaseException:  # a signal, a scheduler that does not answer: close what started
                self.close()
                raise

    def _start_dask(self, workers: int, scheduler: str | None) -> None:
        from dask.distributed import Client, LocalCluster
        from distributed.utils import silence_logging_cmgr

        # Dask's own logging in this process (a client that lost its scheduler logs each try to
        # reconnect, with its traceback) would bury the project's messages: what matters reaches
        # the user anyway, as a row's failure or WorkersLost.
        self._quiet.enter_context(silence_logging_cmgr(logging.CRITICAL))
        if scheduler is not None:
            try:
                self.client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
            except OSError as error:
                raise SchedulerUnreachable(f"no Dask scheduler answered at {scheduler} within "
                                           f"{SCHEDULER_TIMEOUT:g} s ({error}); is it running, and is the "
                                           "address right?") from None
            try:
                self.client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT)
            except TimeoutError:
                raise SchedulerUnreachable(f"the Dask scheduler at {scheduler} has no worker (none joined "
                                           f"within {SCHEDULER_TIMEOUT:g} s): start one with 'dask worker "
                                           f"{scheduler}'") from None
            return
        import dask

        # No dashboard, so nothing shows the workers' profiles: sampling their stacks every
        # 10 ms only slows the runs (a tuning evaluation: 0.495 s with it, 0.409 s without).
        # Dask's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536, so that glibc hands
        # freed memory back to the system at once: each run then pays for fresh pages for its
        # arrays again (a tuning run 2.97 ms without it, 3.85 ms with it, in one process); a run's
        # memory is small and comes back at the next run, so the workers keep glibc's default.
        # The worker processes' logging is silenced as this process's is (see above).
        with dask.config.set({"distributed.worker.profile.enabled": False,
                              "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}), \
                signals_held_back():
            # The scheduler's HTTP server (its health routes) on a free port: on its default
            # one, a second cluster on the machine warns that the port is taken.
            try:
                self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                            dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                                            silence_logs=logging.CRITICAL)
            except Exception as error:  # a worker process killed or failing while it starts
                cause = f"{type(error).__name__}: {error}"
                if error.__cause__ is not None:
                    cause += f" ({error.__cause__})"
                raise ClusterStartFailed(
                    f"the Dask cluster of {workers} worker process(es) did not start ({cause}); run "
                    "serially with --workers 0, or check that a new Python process starts here "
                    "(its sitecustomize, PYTHONPATH, memory)") from None
            self.client = Client(self.cluster)

    @property
    def workers(self) -> int:
        """The Dask workers the runs go to (0: serially in this process)."""
        # nthreads() asks the scheduler for every worker (scheduler_info() lists at most 5 in some
        # versions of distributed)
        return len(self.client.nthreads()) if self.client is not None else 0

    def map(self, ssp: Path, cases: dict[int, dict], stop_time, step) -> Iterable[tuple[int, dict]]:
        """Yield (case index, row) as runs finish."""
        if self.client is None:
            yield from zip(cases, run_cases(ssp, cases.values(), stop_time, step))
            return
        from dask.distributed import as_completed

        ssp = Path(ssp)
        content = file_digest(ssp)  # an .ssp rebuilt in place is another one
        if content not in self._on_cluster:
            # A task's result, not scattered data: when every worker holding it dies, the
            # scheduler computes it again from the task (which holds the bytes) on a new worker.
            self._on_cluster[content] = self.client.submit(_the_bytes, ssp.read_bytes(), pure=False)
        ssp_data = self._on_cluster[content]
        # A run on a worker that dies is moved to another (retries covers errors raised on the
        # way); when none is left the sweep stops, its finished rows written.
        from concurrent.futures import CancelledError

        from distributed import KilledWorker
        from distributed.comm.core import CommClosedError

        items = list(cases.items())

        def submit(chunk):
            return self.client.submit(run_batch_from_bytes, ssp_data, chunk, stop_time, step, pure=False, retries=2)
        if self.batch is not None:
            futures = [submit(items[first:first + self.batch]) for first in range(0, len(items), self.batch)]
            items = []
        else:  # one run per worker first, to time them; the rest in batches of the measured size
            workers = max(1, self.workers)
            futures = [submit([item]) for item in items[:workers]]
            items = items[workers:]
        completed = as_completed(futures)
        try:
            while not completed.is_empty():
                try:
                    rows, seconds = self._rows_of(self._next_finished(completed, futures))
                except (CancelledError, KilledWorker, CommClosedError) as error:
                    detail = " ".join(str(error).split())  # Dask's messages run over lines
                    raise WorkersLost(f"the Dask cluster lost its workers or its scheduler ({type(error).__name__}: "
                                      f"{detail})") from None
                if items:
                    batch = automatic_batch(seconds / len(rows), len(items), workers)
                    for first in range(0, len(items), batch):
                        futures.append(submit(items[first:first + batch]))
                        completed.add(futures[-1])
                    items = []
                yield from rows
        finally:
            for future in futures:
                future.cancel()

    def _next_finished(self, completed, futures):
        """The next future of ``completed`` (made of ``futures``) to finish, as soon as it does;
        WorkersLost when none does within the stall timeout."""
        from distributed import wait

        deadline = time.monotonic() + self.stall_timeout
        while not completed.has_ready():
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._stalled()
            pending = [future for future in futures if not future.done()]
            if not pending:  # finished, and about to be handed to ``completed``
                time.sleep(0.001)
                continue
            try:
                wait(pending, timeout=min(left, STALL_POLL), return_when="FIRST_COMPLETED")
            except TimeoutError:  # distributed's TimeoutError is the built-in one
                pass
        return next(completed)

    def _rows_of(self, future):
        """The result of a finished task. A worker that died or stopped before handing it over
        leaves the client waiting for it, for ever when no worker is left: after the stall timeout
        the task is cancelled, which ends the wait cleanly (a wait abandoned by a timeout leaves
        Dask's gather to print an AllExit traceback at the exit). A cancel can itself wait for a
        stopped worker, so the wait ends CANCEL_GRACE seconds later in any case."""
        from concurrent.futures import CancelledError

        given_up = threading.Event()

        def give_up():
            given_up.set()
            future.cancel()
        timer = threading.Timer(self.stall_timeout, give_up)
        timer.daemon = True
        timer.start()
        try:
            return future.result(timeout=self.stall_timeout + CANCEL_GRACE)
        except CancelledError:
            if given_up.is_set():
                raise self._stalled() from None
            raise
        except TimeoutError:  # distributed's TimeoutError is the built-in one
            raise self._stalled() from None
        finally:
            timer.cancel()

    def _stalled(self) -> WorkersLost:
        return WorkersLost(f"no run finished for {self.stall_timeout:g} s (--stall-timeout): the Dask workers are "
                           "stopped, hung or gone")

    def close(self) -> None:
        """Shut the cluster down; a slow or failed shutdown is reported, never raised, since the
        runs' results are already written."""
        for part in (self.client, self.cluster):
            if part is None:
                continue
            try:
                part.close()
            except Exception as error:
                print(f"phantom-cosim: warning: closing the Dask {type(part).__name__} failed "
                      f"({type(error).__name__}: {error}); the results are written", file=sys.stderr)
        self._quiet.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Progress:
    """One status line on stderr: items done of the total, failed, elapsed and estimated time
    left, and an optional detail (sweeps count runs, tuning evaluations). On a terminal the line
    is redrawn in place; into a file or a pipe (a log) a plain line goes out at each tenth of the
    work, at least every LOG_EVERY seconds, and at the end."""

    LOG_EVERY = 30.0  # s

    def __init__(self, total: int, already_done: int = 0, stream=sys.stderr, unit: str = "runs"):
        self.total, self.done, self.failed = total, already_done, 0
        self.start, self.started_with = time.monotonic(), already_done
        self.stream, self.unit = stream, unit
        self.terminal = getattr(stream, "isatty", lambda: False)()
        self._logged_at, self._logged_tenth = self.start, 10 * already_done // total if total else 0

    def update(self, failed: bool = False, detail: str = "") -> None:
        self.done += 1
        self.failed += bool(failed)
        now = time.monotonic()
        elapsed = now - self.start
        rate = (self.done - self.started_with) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        status = (f"{self.done}/{self.total} {self.unit}, {self.failed} failed, {elapsed:.0f} s elapsed, "
                  f"{'?' if math.isinf(left) else f'{left:.0f}'} s left{'; ' + detail if detail else ''}")
        if self.terminal:
            width = 30
            filled = int(width * self.done / self.total) if self.total else width
            self.stream.write(f"\r[{'#' * filled + '-' * (width - filled)}] {status} ")
            if self.done == self.total:
                self.stream.write("\n")
        else:
            tenth = 10 * self.done // self.total if self.total else 10
            if self.done == self.total or tenth > self._logged_tenth or now - self._logged_at >= self.LOG_EVERY:
                self.stream.write(status + "\n")
                self._logged_at, self._logged_tenth = now, tenth
        self.stream.flush()
