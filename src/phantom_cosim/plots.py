"""The report's figures (13-16) from a run: force, tip position, joint angles, error."""

from __future__ import annotations

from pathlib import Path

from .outputs import save_figure

AXES = ("x", "y", "z")


def _figure(rows: int):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(rows, 1, sharex=True, figsize=(8, 2.2 * rows + 0.6), squeeze=False)
    return plt, figure, axes[:, 0]


def write_plots(result, out_dir: Path) -> list[Path]:
    """Write force.png, tip_position.png, joint_angles.png and tracking_error.png."""
    out_dir = Path(out_dir)
    time = result.time
    written = []

    def save(plt, figure, name, title):
        figure.suptitle(title)
        figure.axes[-1].set_xlabel("time (s)")
        figure.tight_layout()
        written.append(save_figure(figure, out_dir / name, dpi=110))
        plt.close(figure)

    plt, figure, axes = _figure(3)
    force = result.role_vector("controller", "F")
    for i, ax in enumerate(axes):
        ax.plot(time, force[:, i])
        ax.set_ylabel(f"F{AXES[i]} (N)")
        ax.grid(True, alpha=0.3)
    save(plt, figure, "force.png", "Controller force output")

    plt, figure, axes = _figure(3)
    desired, actual = result.role_vector("planner", "p_ref"), result.role_vector("plant", "p")
    for i, ax in enumerate(axes):
        ax.plot(time, desired[:, i] * 1e3, "--", label="desired")
        ax.plot(time, actual[:, i] * 1e3, label="actual")
        ax.set_ylabel(f"{AXES[i]} (mm)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    save(plt, figure, "tip_position.png", "End-effector position, desired and actual")

    plt, figure, axes = _figure(1)
    q = result.role_vector("plant", "q")
    for i in range(3):
        axes[0].plot(time, q[:, i], label=f"q{i + 1}")
    axes[0].set_ylabel("joint angle (rad)")
    axes[0].grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    save(plt, figure, "joint_angles.png", "Joint angles")

    plt, figure, axes = _figure(3)
    error = desired - actual
    for i, ax in enumerate(axes):
        ax.plot(time, error[:, i] * 1e3)
        ax.set_ylabel(f"e{AXES[i]} (mm)")
        ax.grid(True, alpha=0.3)
    save(plt, figure, "tracking_error.png", "Desired minus actual end-effector position")
    return written
