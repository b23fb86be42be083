"""The report's figures (13-16) from a run: force, tip position, joint angles, error.

Every figure has three panels of one size, a legend on each, and dotted lines at the
planner's segment corners and a dashed line at the trajectory's end.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .outputs import save_figure

AXES = ("x", "y", "z")


def _events(result) -> tuple[np.ndarray, float | None]:
    """Times of the segment corners and of the trajectory's end (None if not reached)."""
    planner = result.roles["planner"]
    time, segment, done = result.time, result[f"{planner}.segment"], result[f"{planner}.done"] > 0.5
    corners = time[1:][np.diff(segment) != 0]
    end = float(time[np.argmax(done)]) if done.any() else None
    return corners, end


def write_plots(result, out_dir: Path) -> list[Path]:
    """Write force.png, tip_position.png, joint_angles.png and tracking_error.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    time = result.time
    corners, end = _events(result)
    desired, actual = result.role_vector("planner", "p_ref"), result.role_vector("plant", "p")
    panels = {
        "force.png": ("Controller force output",
                      [(f"F{a} (N)", [("F", result.role_vector("controller", "F")[:, i], "-")])
                       for i, a in enumerate(AXES)]),
        "tip_position.png": ("End-effector position, desired and actual",
                             [(f"{a} (mm)", [("desired", desired[:, i] * 1e3, "--"), ("actual", actual[:, i] * 1e3, "-")])
                              for i, a in enumerate(AXES)]),
        "joint_angles.png": ("Joint angles",
                             [(f"q{i + 1} (rad)", [(f"q{i + 1}", result.role_vector("plant", "q")[:, i], "-")])
                              for i in range(3)]),
        "tracking_error.png": ("Desired minus actual end-effector position",
                               [(f"e{a} (mm)", [(f"e{a}", (desired - actual)[:, i] * 1e3, "-")])
                                for i, a in enumerate(AXES)]),
    }
    written = []
    for name, (title, rows) in panels.items():
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.2))
        for ax, (label, lines) in zip(axes, rows):
            for line_label, values, style in lines:
                ax.plot(time, values, style, label=line_label)
            for corner in corners:
                ax.axvline(corner, color="0.6", linestyle=":", linewidth=0.8)
            if end is not None:
                ax.axvline(end, color="0.3", linestyle="--", linewidth=0.8, label="trajectory end")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small")
        axes[-1].set_xlabel("time (s)")
        figure.suptitle(title + ("" if not len(corners) else " (dotted: segment corners)"))
        figure.tight_layout()
        written.append(save_figure(figure, out_dir / name, dpi=110))
        plt.close(figure)
    return written
