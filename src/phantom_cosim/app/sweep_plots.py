"""The plots of a parameter sweep: each metric against each varied parameter, one figure per parameter."""

from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path

import numpy as np

from ..master.parameters import find_parameter
from ..master.ssp import load_system
from ..outputs import save_figure
from .runs import AXES


def parameter_units(ssp, names: list[str]) -> dict[str, str]:
    """The unit of each ``component.variable`` (empty for none), as the FMUs declare it."""
    with load_system(ssp) as system:
        return {name: find_parameter(system, name)[1].unit or "" for name in names}



# A file name is at most 255 bytes on common file systems; a parameter name may be longer (a
# component may be named anything): past this, a digest of the full name keeps it unique.
LONGEST_PLOT_STEM = 120


def sweep_plot_name(parameter: str) -> str:
    """sweep_<parameter>.png, with only letters, digits, '.', '_' and '-' (controller.Kp[1] ->
    sweep_controller.Kp_1.png), shortened with a digest when the name is long."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", parameter.replace("]", "")).strip("_.")
    if len(stem) > LONGEST_PLOT_STEM:
        stem = f"{stem[:LONGEST_PLOT_STEM - 17]}-{hashlib.sha256(parameter.encode()).hexdigest()[:16]}"
    return f"sweep_{stem}.png"


GROUP_MARKERS = ("o", "s", "^", "D", "v", "P")


def _is_number(value) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


def _groups(rows: list[dict], others: list[str]) -> list[tuple[str, list[dict]]]:
    """The rows split by the values of the other swept parameters, each group labelled with
    them; one unlabelled group when they are too many to tell apart (random draws)."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(str(row[name]) for name in others), []).append(row)
    if not others or len(groups) > len(GROUP_MARKERS):
        return [("", rows)]
    return [(", ".join(f"{name} = {value}" for name, value in zip(others, key)), members)
            for key, members in groups.items()]


def _say_when_flat(ax, runs: int, unit: str) -> None:
    """A panel whose points all have one value says so (and the value), rather than showing a
    line that looks like a failure to plot."""
    values = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()])
    values = values[np.isfinite(values)]
    if len(values) and np.ptp(values) <= 1e-12 * max(1.0, abs(values[0])):
        ax.text(0.5, 0.85, f"the same in all {runs} runs: {values[0]:.4g} {unit}", transform=ax.transAxes,
                ha="center", va="top", fontsize="small", bbox={"facecolor": "white", "edgecolor": "0.7"})


def write_sweep_plots(rows: list[dict], parameters: list[str], out_dir: Path,
                      units: dict[str, str] | None = None) -> list[Path]:
    """For each swept parameter, the mean |error| per axis, completion time and peak torque;
    with other parameters swept too, each of their values has its own marker and line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    for parameter in parameters:
        if not all(_is_number(r[parameter]) for r in ok):
            continue  # a non-numeric parameter (a list of waypoints) has no axis
        others = [name for name in parameters if name != parameter]
        groups = _groups(ok, others)
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.5))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for (label, members), marker in zip(groups, GROUP_MARKERS):
            members = sorted(members, key=lambda r: float(r[parameter]))
            x = [float(r[parameter]) for r in members]
            line = "-" if label else ""
            for color, axis in zip(colors, AXES):
                axes[0].plot(x, [float(r[f"error_mean_abs_{axis}_m"]) * 1e3 for r in members], marker + line,
                             color=color, linewidth=0.8, label=axis if marker == "o" else None)
            axes[1].plot(x, [float(r["completion_time_s"]) if r["completion_time_s"] not in ("", None) else np.nan
                             for r in members], marker + line, color="0.3", linewidth=0.8)
            for color, joint in zip(colors, (1, 2, 3)):
                axes[2].plot(x, [float(r[f"tau_peak_{joint}_Nm"]) for r in members], marker + line, color=color,
                             linewidth=0.8, label=f"joint {joint}" if marker == "o" else None)
        for ax, label, unit_text in zip(axes, ("mean |error| (mm)", "completion (s)", "peak |tau| (N.m)"),
                                        ("mm", "s", "N.m")):
            ax.set_ylabel(label)
            _say_when_flat(ax, len(ok), unit_text)
        unit = (units or {}).get(parameter)
        axes[2].set_xlabel(f"{parameter} ({unit})" if unit else parameter)
        for ax in (axes[0], axes[2]):
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")  # beside the points
        for ax in axes:
            ax.grid(True, alpha=0.3)
        mixed = f"; {', '.join(others)} vary too" if others and not groups[0][0] else ""
        figure.suptitle(f"sweep over {parameter} ({len(ok)} runs ok, {len(rows) - len(ok)} failed{mixed})")
        figure.tight_layout()
        if groups[0][0]:  # the markers tell the other parameters' values apart in every panel
            handles = [Line2D([], [], marker=m, color="0.3", linewidth=0.8) for m, _ in zip(GROUP_MARKERS, groups)]
            figure.legend(handles, [label for label, _ in groups], loc="lower center", ncols=min(3, len(groups)),
                          fontsize="small", title="markers, in every panel", title_fontsize="small")
            figure.subplots_adjust(bottom=0.1 + 0.03 * math.ceil(len(groups) / 3))
        path = out_dir / sweep_plot_name(parameter)
        save_figure(figure, path, dpi=100)
        plt.close(figure)
        written.append(path)
    return written
