"""An actuator drop-out with the step-wise Execution: plant.tau[2] held at 0 for 50 ms.

    python examples/actuator_dropout.py [--out examples/output/actuator_dropout.png]

Runs the default task twice, undisturbed and with joint 2's torque input overridden from
t = 0.5 s to 0.55 s, and plots the tracking error p_ref - p of both.
"""

import argparse
from pathlib import Path

from phantom_cosim import Execution, MemoryRecorder
from phantom_cosim.fmu.build import DEFAULT_BUILD_DIR, build_all

DROP_START, DROP_END, STOP = 0.5, 0.55, 1.5


def run(ssp, drop_out: bool):
    with Execution.from_ssp(ssp) as execution:
        recorder = execution.add_observer(MemoryRecorder())
        execution.initialize()
        if drop_out:
            execution.simulate_until(DROP_START)
            execution.set("plant.tau[2]", 0.0)       # held against the controller's command
            execution.simulate_until(DROP_END)
            execution.release("plant.tau[2]")        # the connection drives it again
        execution.simulate_until(STOP)
    return recorder.result()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples") / "output" / "actuator_dropout.png")
    args = parser.parse_args()
    ssp = build_all(DEFAULT_BUILD_DIR, force=False)
    runs = {"undisturbed": run(ssp, False), "tau[2] = 0 for 50 ms": run(ssp, True)}

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.2))
    for label, result in runs.items():
        error = (result.vector("planner.p_ref") - result.vector("plant.p")) * 1e3
        for i, ax in enumerate(axes):
            ax.plot(result.time, error[:, i], label=label)
    for i, ax in enumerate(axes):
        ax.axvspan(DROP_START, DROP_END, color="tab:red", alpha=0.15, label="drop-out" if i == 0 else None)
        ax.set_ylabel(f"e{'xyz'[i]} (mm)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    figure.suptitle("Tracking error p_ref - p with an actuator drop-out on joint 2")
    figure.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out, dpi=100)
    print(args.out)


if __name__ == "__main__":
    main()
