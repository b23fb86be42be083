"""Accuracy figures of the blocks and the loop, printed side by side.

    python benchmarks/accuracy.py [--quick]

IK round trip; the plant FMU against scipy for each sub-step setting (with its doStep cost);
the co-simulation against the in-process loop, the continuous-time loop, fmpy's
simulate_ssp and libcosim; what stepping to the planner's segment switches (FMI 3.0 events)
would change. --quick: 200 IK points, 0.1 s of torque, 1 s of the loop (one switch).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from options import benchmark_parser, run_benchmark

from phantom_cosim.app.reference import LoopSetup, held_torque_reference, simulate_continuous, simulate_in_process
from phantom_cosim.fmu.build import build_all
from phantom_cosim.master.interop import run_fmpy_ssp, run_libcosim
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system
from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.master.ssp import load_system
from phantom_cosim.model import JointLimits, PhantomRobot, RobotParameters

# (IK points, seconds of held torque on the plant, seconds of the loop)
SIZES = {"full": (5000, 1.0, 3.0), "quick": (200, 0.1, 1.0)}
L1, L2 = RobotParameters().l1, RobotParameters().l2
ROBOT = PhantomRobot()


def inverse_kinematics_round_trip(n=5000, seed=1):
    rng, limits, worst, count = np.random.default_rng(seed), JointLimits(), 0.0, 0
    while count < n:
        q = rng.uniform(limits.q_min, limits.q_max)
        if limits.violation(q) is None and L1 * math.cos(q[1]) + L2 * math.sin(q[2]) > 1e-3:
            worst = max(worst, float(np.max(np.abs(ROBOT.ikine(ROBOT.fkine(q)) - q))))
            count += 1
    print(f"IK(FK(q)) - q over {n} random reachable q: worst {worst:.2e} rad")


def plant_settings(plant_fmu: Path, duration: float = 1.0):
    robot = ROBOT
    q0 = np.array([0.1, 0.2, 0.3])
    print(f"\nplant FMU vs scipy DOP853 (rtol 1e-12), {duration:g} s of a held sinusoidal torque:")
    print(f"{'step h (s)':>11} {'max_substep (s)':>16} {'RK4 steps/h':>12} {'max |q err| (rad)':>18} "
          f"{'doStep (us)':>12}")
    for h in (1e-3, 1e-2):
        n = round(duration / h)
        t = np.arange(n) * h
        torques = np.column_stack([0.05 * np.sin(3 * t), -0.0163 + 0.01 * np.sin(4 * t), -0.01 * np.cos(2 * t)])
        reference = held_torque_reference(robot, q0, np.zeros(3), torques, h)[:, :3]
        for max_substep in (2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2):
            if max_substep > h:
                continue
            fmu = SingleFmu(plant_fmu, {"q_start[1]": 0.1, "q_start[2]": 0.2, "q_start[3]": 0.3,
                                        "max_substep": max_substep})
            angles, cost = [fmu.get_vector("q")], 0.0
            for k, tau in enumerate(torques):
                fmu.set_vector("tau", tau)
                start = time.perf_counter()
                fmu.step(k * h, h)
                cost += time.perf_counter() - start
                angles.append(fmu.get_vector("q"))
            fmu.close()
            error = np.max(np.abs(np.array(angles) - reference))
            print(f"{h:>11g} {max_substep:>16g} {math.ceil(h / max_substep - 1e-9):>12d} {error:>18.2e} "
                  f"{cost / n * 1e6:>12.1f}")


def loop_references(ssp: Path, stop: float):
    with load_system(ssp) as system:
        values = resolve_parameters(system)
        setup = LoopSetup.from_system(system, values)
        ours = run_system(system, values, stop_time=stop)
        tip = ours.vector("plant.p")
        in_process = simulate_in_process(setup, ours.time)
        print(f"\nclosed loop, default task, h = 1 ms, 0-{stop:g} s:")
        signals = [("plant", "p"), ("plant", "q"), ("plant", "qd"), ("controller", "F"),
                   ("controller", "tau"), ("planner", "p_ref")]
        difference = max(np.max(np.abs(in_process[name] - ours.vector(f"{component}.{name}")))
                         for component, name in signals)
        print(f"  co-simulation vs in-process loop, max |difference| over all signals: {difference:.1e}")
        for h in (1e-3, 5e-4):
            run = run_system(system, values, stop_time=stop, step=h)
            continuous = simulate_continuous(setup, run.time)
            gap = np.max(np.linalg.norm(run.vector("plant.p") - continuous["p"], axis=1))
            print(f"  sampled (h = {h * 1e3:g} ms) vs continuous-time loop, max tip distance: {gap * 1e3:.4f} mm")
        fmpy_rows = run_fmpy_ssp(system, values, stop, 1e-3)
        fmpy_tip = np.column_stack([fmpy_rows[f"plant.p[{i}]"] for i in (1, 2, 3)])
        n = len(ours.time) - 1
        print(f"  fmpy simulate_ssp vs this master, max tip distance: "
              f"{np.max(np.linalg.norm(fmpy_tip[:n] - tip[1:n + 1], axis=1)) * 1e3:.4f} mm")
        record = [f"plant.p[{i}]" for i in (1, 2, 3)]
        lc = run_libcosim(system, {}, stop, 1e-3, record)
        lc_tip = np.column_stack([lc[name] for name in record])
        k = np.round(lc["time"] / 1e-3).astype(int)
        gap = np.linalg.norm(lc_tip - tip[k], axis=1)
        print(f"  libcosim vs this master, max tip distance: {gap.max() * 1e3:.4f} mm over the run, "
              f"{gap[lc['time'] >= 0.2].max() * 1e3:.4f} mm from 0.2 s on")


def segment_switch_instants(ssp: Path, stop: float, h: float = 1e-3):
    """What FMI 3.0 events at the planner's segment switches could give a master that steps to
    them: the loop without FMUs (on the 1 ms grid it equals the co-simulation to 1e-15, tested),
    on that grid and on it with the switch instants added, each against the continuous-time
    loop, compared at the 1 ms points."""
    with load_system(ssp) as system:
        setup = LoopSetup.from_system(system, resolve_parameters(system))
    grid = np.arange(round(stop / h) + 1) * h
    switches = np.array([t for t in setup.path.switch_times if 0.0 < t < stop])
    with_switches = np.unique(np.concatenate([grid, switches]))
    on_grid = np.isin(np.round(with_switches, 12), np.round(grid, 12))
    continuous = simulate_continuous(setup, with_switches)["p"][on_grid]
    print(f"\nsegment switches at {', '.join(f'{t:.6f}' for t in switches)} s, off the 1 ms grid by "
          f"{', '.join(f'{(t - round(t / h) * h) * 1e3:+.4f}' for t in switches)} ms:")
    for label, times, kept in (("1 ms grid", grid, slice(None)),
                               ("1 ms grid + switch instants", with_switches, on_grid)):
        rows = simulate_in_process(setup, times)
        tip, desired = rows["p"][kept], rows["p_ref"][kept]
        gap = np.linalg.norm(tip - continuous, axis=1) * 1e3
        tracking = np.linalg.norm(desired - tip, axis=1).mean() * 1e3
        print(f"  {label:28}: tip vs continuous loop max {gap.max():.4f} mm, mean {gap.mean():.4f} mm; "
              f"mean tip distance ||p_ref - p|| {tracking:.4f} mm")


def main():
    args = benchmark_parser(__doc__).parse_args()
    points, torque_duration, loop_stop = SIZES["quick" if args.quick else "full"]
    ssp = build_all(args.build_dir, force=False)
    inverse_kinematics_round_trip(points)
    plant_settings(args.build_dir / "fmus" / "PhantomPlant.fmu", torque_duration)
    loop_references(ssp, loop_stop)
    segment_switch_instants(ssp, loop_stop)


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
