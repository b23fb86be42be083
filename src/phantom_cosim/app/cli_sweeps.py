"""The sweep and tune commands of the command line: many runs, serially or on Dask."""

from __future__ import annotations

import argparse
import functools
import json
import signal
import sys
import time

from ..master.results import SimulationInterrupted
from ..master.stopping import SIGNALS
from .cli_common import check_out, replaced_ssp_of, resume_command_of


def check_workers(args) -> None:
    """Refuse more local worker processes than this process has cores (exit 2): a worker runs one
    case at a time, so more only share the cores, and a thousand exhaust the machine."""
    from .local_cluster import local_cores

    cores = local_cores()
    if args.scheduler is None and args.workers > cores:
        args.parser.error(f"--workers {args.workers}: this process may run on {cores} core(s) of this machine; give "
                          f"0 to {cores}, or send the runs to a --scheduler")


def executor_of(args):
    from .runs import Executor

    return Executor(workers=args.workers, scheduler=args.scheduler, batch=args.batch,
                    stall_timeout=args.stall_timeout)


def _varied_names(args) -> set[str]:
    """The COMPONENT.VARIABLE of each --vary."""
    return {text.partition("=")[0].strip() for text in args.vary}


def reporting_stops(results: str, file_name: str):
    """A command that, stopped by a signal (exit 128 + its number) or by the loss of its Dask
    workers (exit 1), says where its ``results`` so far are (``file_name`` in --out) and the
    command that continues it, wherever it was stopped: a cluster starting, a run, a report."""
    def decorate(command):
        @functools.wraps(command)
        def run(args: argparse.Namespace) -> int:
            from .runs import WorkersLost

            path = args.out / file_name
            try:
                return command(args)
            except (KeyboardInterrupt, SimulationInterrupted):
                status, what = 128 + (SIGNALS.signum or signal.SIGINT), "interrupted:"
            except WorkersLost as error:
                status, what = 1, f"phantom-cosim: error: {error};"
            kept = f"{results} are in {path}" if path.is_file() else "nothing was kept yet"
            print(f"\n{what} {kept}; continue with: {resume_command_of(args)}", file=sys.stderr)
            return status
        return run
    return decorate


@reporting_stops("the finished runs", "sweep.csv")
def sweep_command(args: argparse.Namespace) -> int:
    from ..master.parameters import ParameterValueError
    from ..outputs import FolderLock, OutputError, prepare_folder
    from . import sweep, sweep_plots
    from .roles import MissingRoleError
    from .runs import Progress
    from .sweep import run_sweep
    from .sweep_cases import SweepSpecError, make_cases, parse_variation

    check_out(args, (sweep.TABLE_NAME, sweep.CASES_NAME))
    check_workers(args)
    ssp = replaced_ssp_of(args, given=_varied_names(args))
    try:
        variations = [parse_variation(text) for text in args.vary]
        cases = make_cases(ssp, variations, args.random, args.seed)
    except (SweepSpecError, ParameterValueError, MissingRoleError) as error:
        args.parser.error(str(error))
    done_before = 0
    table = args.out / "sweep.csv"
    if args.resume and table.is_file():
        done_before = max(0, table.read_bytes().count(b"\n") - 1)  # whatever it holds: run_sweep judges it
    progress = Progress(len(cases), min(done_before, len(cases)))
    # The folder stays locked until the plots are written: another sweep started meanwhile would
    # replace this one's table under them.
    with FolderLock(prepare_folder(args.out)):
        with executor_of(args) as executor:
            try:
                rows = run_sweep(ssp, cases, args.out, executor, args.stop_time, args.step,
                                 resume=args.resume, progress=lambda row: progress.update(row["status"] != "ok"))
            except SweepSpecError as error:
                args.parser.error(str(error))
            except OutputError as error:
                print(f"\nphantom-cosim: error: {error}; once there is room, continue with: "
                      f"{resume_command_of(args)}", file=sys.stderr)
                return 1
        names = [v.name for v in variations]
        plots = sweep_plots.write_sweep_plots(rows, names, args.out, sweep_plots.parameter_units(ssp, names))
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} runs, {len(failed)} failed; table {table}; plots: "
          f"{', '.join(p.name for p in plots) or 'none'}")
    for row in failed[:5]:
        print(f"  run {row['run']}: {row['status']}: {row['error']}")
    return 0


def search_time(tuner, replayed: int, seconds: float) -> str:
    """What the search took: its evaluations (those replayed from the checkpoint among them) and
    its wall time."""
    runs = len(tuner.trajectories) * len(tuner.variations)
    replay = f", {replayed} replayed from the checkpoint" if replayed else ""
    return f"search: {len(tuner.evaluations)} evaluations ({runs} runs each{replay}) in {seconds:.2f} s"


@reporting_stops("the evaluations so far", "tune_evaluations.jsonl")
def tune_command(args: argparse.Namespace) -> int:
    from ..cache import file_digest
    from ..master.parameters import ParameterValueError
    from ..master.results import SimulationError
    from ..outputs import FolderLock, OutputError, prepare_folder
    from .population import DEFAULT_SEED, check_budget, default_population, run_cmaes
    from .roles import MissingRoleError
    from .runs import Progress
    from .scenario import ScenarioError, parse_waypoints
    from .sweep_cases import SweepSpecError, make_cases, parse_variation
    from .tune import DEFAULT_TUNING, DEFAULT_VALIDATION, GAIN_NAMES, Tuner, check_start_runs, check_tuning
    from .tune_checkpoint import CHECKPOINT_NAME, CheckpointError, TuningCheckpoint
    from .tune_report import write_tuning_report

    if args.method != "cmaes":
        given = [option for option, value in (("--population", args.population), ("--seed", args.seed))
                 if value is not None]
        if given:
            args.parser.error(f"{' and '.join(given)}: for --method cmaes only ({args.method} has no population "
                              "and draws no random numbers)")
    seed = DEFAULT_SEED if args.seed is None else args.seed
    check_workers(args)
    ssp = replaced_ssp_of(args, given=_varied_names(args) | set(GAIN_NAMES))
    if args.max_evaluations < 1:
        args.parser.error(f"--max-evaluations {args.max_evaluations}: give at least 1")
    try:
        tuning = [parse_waypoints(t) for t in args.trajectory] or DEFAULT_TUNING
        validation = parse_waypoints(args.validate) if args.validate else DEFAULT_VALIDATION
        check_tuning(ssp, tuning, validation, args.speed)
    except (ScenarioError, MissingRoleError) as error:
        args.parser.error(str(error))
    try:
        varied = [parse_variation(text) for text in args.vary]
        variations = make_cases(ssp, varied)
    except (SweepSpecError, ParameterValueError) as error:
        args.parser.error(str(error))
    searched = [v.name for v in varied if v.name in GAIN_NAMES]
    if searched:
        args.parser.error(f"--vary {', '.join(searched)}: the search sets the controller's gains, so a variation "
                          "of one would override the searched value; vary the plant (or another component) instead")
    variations = json.loads(json.dumps(variations))  # as the checkpoint stores them
    check_out(args, (CHECKPOINT_NAME,))
    settings = {"ssp": file_digest(ssp), "trajectories": [[list(p) for p in w] for w in tuning],
                "speed": args.speed, "step": args.step, "method": args.method, "variations": variations}

    def check_population(population: int) -> None:
        try:
            check_budget(args.max_evaluations, population)
        except ValueError as error:
            args.parser.error(str(error))
    if args.method == "cmaes" and args.population is not None:
        check_population(args.population)  # before any cluster starts
    resume_command = resume_command_of(args)
    with executor_of(args) as executor:
        if args.method == "cmaes":  # by default one candidate per worker of the cluster, at least 10
            population = args.population or default_population(executor.workers)
            check_population(population)
            settings.update(population=population, seed=seed)
        tuner = Tuner(ssp, executor, tuning, args.speed, args.step, variations=variations)
        try:
            check_start_runs(tuner, validation)
        except ScenarioError as error:
            args.parser.error(str(error))
        with FolderLock(prepare_folder(args.out)):
            try:
                tuner.checkpoint = TuningCheckpoint(args.out / CHECKPOINT_NAME, settings, args.resume)
            except CheckpointError as error:
                args.parser.error(str(error))
            checkpoint = tuner.checkpoint
            replayed = max(0, len(checkpoint.replay) - 1)  # the first is the start, not a search step
            progress = Progress(args.max_evaluations, already_done=min(replayed, args.max_evaluations),
                                unit="evaluations")
            tuner.on_evaluation = lambda cost, best: progress.update(detail=f"best cost {best:.4f}")
            search_start = time.monotonic()
            try:
                before = tuner.search_evaluation(tuner.start)
                if args.method == "cmaes":
                    best = run_cmaes(tuner, args.max_evaluations, settings["population"], seed)
                else:
                    best = tuner.run(args.max_evaluations)
            except CheckpointError as error:
                print(f"phantom-cosim: error: {error}", file=sys.stderr)
                return 1
            except OutputError as error:  # the checkpoint could not be written
                print(f"phantom-cosim: error: {error}; once there is room, continue with: {resume_command}",
                      file=sys.stderr)
                return 1
            finally:
                checkpoint.close()
            print(search_time(tuner, replayed, time.monotonic() - search_start))
            gains = ", ".join(f"{name} = {value:.6g}" for name, value in zip(GAIN_NAMES, best.gains))
            try:
                search = {key: settings[key] for key in ("method", "population", "seed") if key in settings}
                if args.vary:
                    search["variations"] = variations
                print(write_tuning_report(tuner, before, best, validation, args.out, search))
            except SimulationError as error:
                print(f"phantom-cosim: error: the tuned gains ({gains}) failed their validation run: {error}",
                      file=sys.stderr)
                return 1
            except OSError as error:
                print(f"phantom-cosim: error: the report cannot be written ({error.strerror}); the tuned gains: "
                      f"{gains}; every evaluation is kept in {checkpoint.path}", file=sys.stderr)
                return 1
    return 0

