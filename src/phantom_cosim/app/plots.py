"""The report's figures (13-16) from a run: force, tip position, joint angles, error; and the
joint torques beside their limits.

Every figure has three panels of one size, dotted lines at the planner's segment corners and a
dashed line at the trajectory's end (said in the title); a figure with more than one curve
per panel has one legend for all of them; limits the plant ran with (joint ranges, actuator
torques) are red dashed lines. The y axis is up (gravity acts along -y).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..outputs import save_figure
from .roles import role_vector, roles_of

AXES = ("x", "y", "z")
# The actual path wide and below, the desired one dashed on top of it, so both show.
ACTUAL_STYLE = {"color": "tab:orange", "linewidth": 2.2, "zorder": 2}
DESIRED_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.1, "zorder": 3}


def _events(result) -> tuple[np.ndarray, float | None]:
    """Times of the segment corners and of the trajectory's end (None if not reached)."""
    planner = roles_of(result.system)["planner"]
    time, segment, done = result.time, result[f"{planner}.segment"], result[f"{planner}.done"] > 0.5
    corners = time[1:][np.diff(segment) != 0]
    end = float(time[np.argmax(done)]) if done.any() else None
    return corners, end


# Every file a run may write into its folder, plots and animation included.
RUN_FILES = ("results.csv", "metrics.json", "force.png", "tip_position.png", "joint_angles.png",
             "joint_torques.png", "tracking_error.png", "arm.png", "arm.gif")
LIMIT_STYLE = {"color": "tab:red", "linestyle": "--", "linewidth": 1.0}


def write_plots(result, out_dir: Path) -> list[Path]:
    """Write force.png, tip_position.png, joint_angles.png, joint_torques.png, tracking_error.png
    and arm.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .metrics import plant_limits

    out_dir = Path(out_dir)
    time = result.time
    corners, end = _events(result)
    desired, actual = role_vector(result, "planner", "p_ref"), role_vector(result, "plant", "p")
    joints, tau_max = plant_limits(result.parameters.get(roles_of(result.system)["plant"], {}))
    up = {"y": ", up"}
    # name: (title, [(y label, [(curve label, values, style)], (lower, upper) limit or None)])
    panels = {
        "force.png": ("Controller force output",
                      [(f"F{a} (N){up.get(a, '')}", [("F", role_vector(result, "controller", "F")[:, i], {})], None)
                       for i, a in enumerate(AXES)]),
        "tip_position.png": ("End-effector position, desired and actual",
                             [(f"{a} (mm){up.get(a, '')}", [("actual", actual[:, i] * 1e3, ACTUAL_STYLE),
                                                             ("desired", desired[:, i] * 1e3, DESIRED_STYLE)], None)
                              for i, a in enumerate(AXES)]),
        "joint_angles.png": ("Joint angles, red dashed: each joint's range",
                             [(f"q{i + 1} (rad)", [(f"q{i + 1}", role_vector(result, "plant", "q")[:, i], {})],
                               (joints.q_min[i], joints.q_max[i])) for i in range(3)]),
        "joint_torques.png": ("Joint torques, red dashed: the actuator limits +-tau_max",
                              [(f"tau{i + 1} (N.m)", [(f"tau{i + 1}", role_vector(result, "controller", "tau")[:, i],
                                                       {})], (-tau_max[i], tau_max[i])) for i in range(3)]),
        "tracking_error.png": ("Desired minus actual end-effector position",
                               [(f"e{a} (mm){up.get(a, '')}", [(f"e{a}", (desired - actual)[:, i] * 1e3, {})], None)
                                for i, a in enumerate(AXES)]),
    }
    marks = [text for text, shown in (("dotted: segment corners", len(corners)),
                                      ("dashed: trajectory end", end is not None)) if shown]
    written = []
    for name, (title, rows) in panels.items():
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.2))
        for ax, (label, lines, limits) in zip(axes, rows):
            for line_label, values, style in lines:
                ax.plot(time, values, label=line_label, **style)
            for limit in limits or ():
                ax.axhline(limit, **LIMIT_STYLE)
            for corner in corners:
                ax.axvline(corner, color="0.6", linestyle=":", linewidth=0.8)
            if end is not None:
                ax.axvline(end, color="0.3", linestyle="--", linewidth=0.8)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time (s)")
        figure.suptitle(title + (f"\n({'; '.join(marks)})" if marks else ""))
        figure.tight_layout()
        if len(rows[0][1]) > 1:
            handles, labels = axes[0].get_legend_handles_labels()
            figure.legend(handles[::-1], labels[::-1], loc="upper right", ncols=len(labels), fontsize="small",
                          bbox_to_anchor=(0.98, 0.955))
            figure.subplots_adjust(top=0.9)
        written.append(save_figure(figure, out_dir / name, dpi=110))
        plt.close(figure)
    written.append(write_arm_figure(result, out_dir))
    return written


def _arm_of(result):
    from ..model import PhantomRobot
    from .task_parameters import robot_parameters

    return PhantomRobot(robot_parameters(result.parameters.get(roles_of(result.system)["plant"], {})))


def _draw_arm_axes(plt, title: str, figure=None, position=111):
    figure = figure or plt.figure(figsize=(7, 6.5))
    ax = figure.add_subplot(position, projection="3d")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_zlabel("y (mm), up")
    ax.set_title(title)
    return figure, ax


def _links(points):
    """(x, z, y) in mm for matplotlib's 3D axes, whose third axis is up: y is up here."""
    return points[..., 0] * 1e3, points[..., 2] * 1e3, points[..., 1] * 1e3


def _true_scale(ax, points, margin_mm: float = 15.0) -> None:
    """Equal millimetres on the three axes, around every drawn point."""
    coordinates = [np.ravel(c) for c in _links(points)]
    low = np.array([c.min() for c in coordinates]) - margin_mm
    high = np.array([c.max() for c in coordinates]) + margin_mm
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_zlim(low[2], high[2])
    ax.set_box_aspect(high - low)


def _distinct_poses(arm, q, poses: int, apart_mm: float = 3.0) -> np.ndarray:
    """Up to ``poses`` evenly spaced rows of ``q``, leaving out a pose whose joints all lie within
    ``apart_mm`` of one drawn before (an arm at rest would hide the poses under it)."""
    kept = []
    for k in np.linspace(0, len(q) - 1, poses).round().astype(int):
        points = arm.link_points(q[k]) * 1e3
        if all(np.abs(points - arm.link_points(q[j]) * 1e3).max() > apart_mm for j in kept):
            kept.append(k)
    return np.array(kept)


def write_arm_figure(result, out_dir: Path, poses: int = 6) -> Path:
    """arm.png: the arm's links at evenly spaced instants (those it moved between), with the
    desired and actual tip paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arm = _arm_of(result)
    q = role_vector(result, "plant", "q")
    desired, actual = role_vector(result, "planner", "p_ref"), role_vector(result, "plant", "p")
    from matplotlib.ticker import MaxNLocator

    figure = plt.figure(figsize=(13, 6.5))
    figure, ax = _draw_arm_axes(plt, "The arm along its task (links at evenly spaced instants)", figure, 121)
    ax.plot(*_links(desired), label="desired tip path", **DESIRED_STYLE)
    ax.plot(*_links(actual), label="actual tip path", **ACTUAL_STYLE)
    instants = _distinct_poses(arm, q, poses)
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(instants)))
    for color, k in zip(colors, instants):
        x, z, y = _links(arm.link_points(q[k]))
        ax.plot(x, z, y, "o-", color=color, linewidth=2.5, markersize=4, label=f"t = {result.time[k]:.2f} s")
    _true_scale(ax, arm.link_points(q[instants]))
    ax.legend(loc="upper left", fontsize="small")
    # At the arm's scale the two paths lie within a line's width: the tip's paths alone, at theirs.
    figure, paths = _draw_arm_axes(plt, "The tip paths alone, at their own scale", figure, 122)
    paths.plot(*_links(desired), label="desired tip path", **DESIRED_STYLE)
    paths.plot(*_links(actual), label="actual tip path", **ACTUAL_STYLE)
    _true_scale(paths, np.vstack([desired, actual]), margin_mm=5.0)
    for axis in (paths.xaxis, paths.yaxis, paths.zaxis):
        axis.set_major_locator(MaxNLocator(5, steps=[1, 2, 5, 10]))
    paths.legend(loc="upper left", fontsize="small")
    figure.tight_layout()
    figure.subplots_adjust(top=0.95)
    path = save_figure(figure, Path(out_dir) / "arm.png", dpi=100)
    plt.close(figure)
    return path


def write_arm_animation(result, out_dir: Path, fps: int = 20, max_frames: int = 120) -> Path:
    """arm.gif: the arm following its task, with the tip's path so far (matplotlib's Pillow writer),
    played in real time; a run longer than ``max_frames`` frames plays faster, and says so."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    from ..outputs import replacing

    arm = _arm_of(result)
    q, tip = role_vector(result, "plant", "q"), role_vector(result, "plant", "p")
    duration = float(result.time[-1] - result.time[0])
    frames = int(min(len(q), max_frames, max(2, round(duration * fps) + 1)))
    frames_at = np.linspace(0, len(q) - 1, frames).round().astype(int)
    speed = duration / ((frames - 1) / fps) if frames > 1 and duration > 0 else 1.0
    played = "" if abs(speed - 1.0) < 0.02 else f" (played at {speed:.2g}x real time)"
    figure, ax = _draw_arm_axes(plt, "")
    ax.plot(*_links(role_vector(result, "planner", "p_ref")), label="desired tip path", **DESIRED_STYLE)
    every = arm.link_points(q[frames_at])
    _true_scale(ax, every)
    (links,) = ax.plot([], [], [], "o-", color="tab:green", linewidth=3, label="arm")
    (path,) = ax.plot([], [], [], color="tab:orange", label="actual tip path")
    ax.legend(loc="upper left", fontsize="small")

    def draw(frame):
        k = frames_at[frame]
        x, z, y = _links(every[frame])
        links.set_data_3d(x, z, y)
        path.set_data_3d(*_links(tip[:k + 1]))
        ax.set_title(f"t = {result.time[k]:.2f} s{played}")
        return links, path

    target = Path(out_dir) / "arm.gif"
    try:  # Pillow picks the format by the extension: .gif last
        with replacing(target, target.with_name(".arm.partial.gif")) as temporary:
            FuncAnimation(figure, draw, frames=len(frames_at), blit=False).save(temporary,
                                                                               writer=PillowWriter(fps=fps))
    finally:
        plt.close(figure)
    return target
