"""Sweeps and tunings on Dask stopped from outside: a Ctrl-C to the whole process group, a signal
while the cluster starts, workers stopped or gone, the scheduler killed. Each ends with the rows
kept, one message and the command that resumes, never a traceback or a wait without end."""

import os
import signal
import subprocess
import sys

import pytest

from helpers import COMMAND, lines_in, wait_until
from phantom_cosim.app.runs import Executor, WorkersLost
from phantom_cosim.app.sweep import read_table, run_sweep

SWEEP = ["sweep", "--vary", "controller.Kp[3]=20:60:200", "--stop-time", "2", "--out", "s"]


def stopped_as_a_group(arguments, cwd, rows: int, signum: int) -> tuple[int, str]:
    """Run the command line in a process group of its own, as a shell runs a job, and send
    ``signum`` to the whole group (a Ctrl-C at a terminal does) once s/sweep.csv has ``rows`` rows."""
    process = subprocess.Popen(COMMAND + arguments, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    wait_until(lambda: lines_in(cwd / "s" / "sweep.csv") > rows, 120)
    os.killpg(process.pid, signum)
    _, stderr = process.communicate(timeout=120)
    return process.returncode, stderr


def test_a_ctrl_c_to_the_process_group_of_a_dask_sweep_stops_it_without_a_traceback_of_the_workers(
        native_ssp, tmp_path):
    returncode, stderr = stopped_as_a_group(SWEEP + ["--ssp", str(native_ssp), "--workers", "2"], tmp_path, 3,
                                            signal.SIGINT)
    assert returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert "interrupted: the finished runs are in s/sweep.csv; continue with: phantom-cosim sweep" in stderr
    assert stderr.rstrip().endswith("--resume")
    assert 3 <= len(read_table(tmp_path / "s" / "sweep.csv")) < 200


def test_a_signal_while_the_local_cluster_starts_waits_for_it_to_be_whole_and_closes_it(monkeypatch):
    """SIGTERM in the middle of the cluster's start (from its own event loop, so at a known
    point) interrupts once the cluster is whole, and the cluster is closed: none is left
    half-started for Dask to trip over at the exit (AssertionError: Status.init)."""
    import dask.distributed

    from phantom_cosim.master.stopping import SIGNALS

    started = []

    class SignalledWhileStarting(dask.distributed.LocalCluster):
        async def _start(self):
            started.append(self)
            os.kill(os.getpid(), signal.SIGTERM)
            await super()._start()

    monkeypatch.setattr(dask.distributed, "LocalCluster", SignalledWhileStarting)
    with SIGNALS.on_signals():
        with pytest.raises(KeyboardInterrupt):
            Executor(1)
        assert SIGNALS.signum == signal.SIGTERM
    assert len(started) == 1 and started[0].status.name == "closed"
    assert not started[0].workers  # and its worker processes with it


def test_a_worker_of_a_local_cluster_takes_no_signal_of_the_terminal(native_ssp):
    """Only the process that owns the cluster handles SIGINT, SIGTERM and SIGHUP: a worker sent
    them goes on running cases (it is stopped by the cluster, when the cluster closes)."""
    with Executor(1) as cluster:
        (pid,) = cluster.client.run(os.getpid).values()
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            os.kill(pid, signum)
        rows = dict(cluster.map(native_ssp, {0: {"controller.Kp[3]": 40.0}}, 0.2, None))
        assert rows[0]["status"] == "ok" and list(cluster.client.run(os.getpid).values()) == [pid]


def test_a_sweep_whose_workers_are_stopped_ends_after_the_stall_timeout_with_its_rows(native_ssp, tmp_path):
    cases = [{"controller.Kp[3]": 20.0 + 10 * i} for i in range(6)]
    with Executor(1, batch=1, stall_timeout=3) as cluster:
        (pid,) = cluster.client.run(os.getpid).values()

        def stop_the_worker(row):
            os.kill(pid, signal.SIGSTOP)

        try:
            with pytest.raises(WorkersLost, match=r"^no run finished for 3 s \(--stall-timeout\): the Dask workers "
                                                  r"are stopped, hung or gone$"):
                run_sweep(native_ssp, cases, tmp_path, cluster, stop_time=1.0, progress=stop_the_worker)
        finally:
            os.kill(pid, signal.SIGCONT)
    rows = read_table(tmp_path / "sweep.csv")
    assert 1 <= len(rows) < 6 and all(r["status"] == "ok" for r in rows)


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def scheduler_and_worker():
    """A `dask scheduler` and one `dask worker` (a nanny and its worker process), as a user
    starts them: (address, scheduler process, worker process)."""
    from pathlib import Path

    from dask.distributed import Client

    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        pytest.skip("no dask command-line tool next to this Python")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], **quiet)
    worker = subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--nworkers", "1",
                               "--no-dashboard"], **quiet)
    try:
        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        yield address, scheduler, worker
    finally:
        for process in (worker, scheduler):
            if process.poll() is None:
                process.kill()
            process.wait(timeout=30)


def _children(pid: int) -> list[int]:
    listed = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(child) for child in listed.split()]


@pytest.mark.slow
@pytest.mark.parametrize("killed", ["the scheduler", "every worker"])
def test_a_sweep_on_a_scheduler_that_loses_it_or_its_workers_ends_with_its_rows_and_the_resume_command(
        native_ssp, tmp_path, scheduler_and_worker, killed):
    address, scheduler, worker = scheduler_and_worker
    process = subprocess.Popen(COMMAND + SWEEP + ["--ssp", str(native_ssp), "--scheduler", address, "--batch", "1",
                                                  "--stall-timeout", "5"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: lines_in(tmp_path / "s" / "sweep.csv") > 3, 120)
    for pid in ([scheduler.pid] if killed == "the scheduler" else [worker.pid, *_children(worker.pid)]):
        os.kill(pid, signal.SIGKILL)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 1, stderr
    assert "Traceback" not in stderr and "distributed" not in stderr, stderr
    message = stderr.strip().splitlines()[-1]
    reason = ("the Dask cluster lost its workers or its scheduler" if killed == "the scheduler"
              else "no run finished for 5 s")
    assert message.startswith(f"phantom-cosim: error: {reason}"), stderr
    assert "the finished runs are in s/sweep.csv; continue with: phantom-cosim sweep" in message
    assert message.endswith("--resume")
    assert 3 <= len(read_table(tmp_path / "s" / "sweep.csv")) < 200
