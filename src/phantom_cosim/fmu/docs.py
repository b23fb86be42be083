"""``documentation/index.html`` of each FMU: what it does, its variables, sources, reference plot."""

from __future__ import annotations

import html
import sys
import zipfile
from pathlib import Path

from .platforms import platforms_in
from .reproducible import read_zip, write_zip

SOURCES = {
    "PhantomPlant": [
        "Dynamic model and parameters: M. C. Cavusoglu, D. Feygin, F. Tendick, \"A Critical Study of the "
        "Mechanical and Electrical Properties of the PHANToM Haptic Interface and Improvements for "
        "High-Performance Control\", Presence 11(6), 2002.",
        "Kinematics and frame: MECH 544 Project III report (PHANToM Model 1.0), section 2.1.",
        "Joint limits and actuator limits: public PHANToM Premium 1.5 data, as collected in the "
        "project's docs/phantom-model.md.",
    ],
    "CartesianPid": [
        "Controller structure and gains: MECH 544 Project III report, section 2.6.1 "
        "(x: Kp 100, Ki 25, Kd 6.85; y: 200, 100, 4; z: 31, 14.5, 1.85).",
        "Jacobian and gravity load N(q): Cavusoglu, Feygin & Tendick, Presence 11(6), 2002.",
    ],
    "LinePlanner": [
        "Line-segment planner p = p0 + v t: MECH 544 Project III report, section 2.5.",
    ],
}

BEHAVIOUR = {
    "PhantomPlant": (
        "Integrates the PHANToM arm's rigid-body dynamics tau = M(q) qdd + C(q, qd) qd + N(q) "
        "(no friction, no rotor inertia) with the input torque held over each communication step, "
        "by classic RK4 sub-steps no longer than <code>max_substep</code>. Outputs the joint angles, "
        "velocities and the tip position. Leaving the joint limits or the actuator torque limits is "
        "logged as a warning; with <code>saturate_torque</code> the applied torque is clipped."),
    "CartesianPid": (
        "Per-axis Cartesian PID on e = p_ref - p: F = Kp e + Ki int(e) + Kd (v_ref - J(q) qd), and the "
        "joint torque tau = J(q)^T F, plus the gravity feed-forward N(q) when "
        "<code>gravity_compensation</code> is true. Outputs depend directly on the inputs of the same "
        "instant; the integral advances in doStep by the error held over the step (forward Euler)."),
    "LinePlanner": (
        "Desired tip position and velocity along straight segments through the first "
        "<code>n_waypoints</code> rows of <code>waypoints</code> at constant <code>speed</code>; holds "
        "the last waypoint (velocity 0, <code>done</code> true) from the end on. Stateless in time: "
        "the output at a communication point depends only on that time."),
}


def _number(value) -> str:
    """A value as a person reads it: 3.14159, 0.38038, 1e-06; anything else (true) as it is."""
    if isinstance(value, bool):
        return str(value).lower()
    try:
        return f"{float(value):.6g}"
    except (TypeError, ValueError):
        return str(value)


def _variable_rows(model_description) -> str:
    rows = []
    for v in model_description.modelVariables:
        cells = [v.name, v.causality, v.type, v.unit or "", "" if v.start is None else _number(v.start),
                 "" if getattr(v, "min", None) is None else _number(v.min),
                 "" if getattr(v, "max", None) is None else _number(v.max), v.description or ""]
        rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    return "\n".join(rows)


def _reference_plot(reference_csv: Path, target: Path, model: str, units: dict[str, str]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fmpy.util import read_csv

    reference = read_csv(reference_csv)
    groups: dict[str, list[str]] = {}
    for name in reference.dtype.names[1:]:
        groups.setdefault(name.split("[")[0], []).append(name)
    figure, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(7, 1.9 * len(groups) + 0.6),
                                squeeze=False)
    for ax, (group, names) in zip(axes[:, 0], groups.items()):
        for name in names:
            ax.plot(reference["time"], reference[name], label=name)
        unit = units.get(names[0])
        ax.set_ylabel(f"{group} ({unit})" if unit else group)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time (s)")
    figure.suptitle(f"{model}: reference result")
    figure.tight_layout()
    figure.savefig(target, dpi=90)
    plt.close(figure)


def add_documentation(fmu_path: Path, model: str, cross_check_dir: Path, work_dir: Path) -> None:
    """Write documentation/index.html and reference.png into the built FMU."""
    from fmpy import read_model_description

    description = read_model_description(str(fmu_path))
    python_version = f"{sys.version_info.major}.{sys.version_info.minor}"
    with zipfile.ZipFile(fmu_path) as archive:
        platforms = platforms_in(archive.namelist())
    plot = work_dir / f"{model}_reference.png"
    _reference_plot(cross_check_dir / f"{model}_ref.csv", plot, model,
                    {v.name: v.unit for v in description.modelVariables if v.unit})
    options = (cross_check_dir / f"{model}_ref.opt").read_text().strip().replace("\n", "; ")
    has_inputs = (cross_check_dir / f"{model}_in.csv").exists()
    sources = "\n".join(f"<li>{html.escape(s)}</li>" for s in SOURCES[model])
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{model}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%;vertical-align:top}}
td:first-child{{white-space:nowrap}}td:last-child{{min-width:18em}}</style></head><body>
<h1>{model}</h1>
<p>{html.escape(description.description or "")}</p>
<h2>What it does</h2><p>{BEHAVIOUR[model]}</p>
<h2>Run-time requirements</h2>
<p>The FMU's model is Python code (in <code>resources/</code>) that runs in CPython 3.10 to 3.13 with
numpy. Binaries: {", ".join(platforms)}. A host that is a Python process (fmpy, libcosimpy) runs it in its
own interpreter. Any other host (a C, C++ or Java program) needs nothing set where such a Python is
installed: the binary starts the Python named in <code>resources/python.txt</code> (the one the FMU was
built with, Python {html.escape(python_version)}), and when that one is missing or has no numpy, one
installed in a standard way (Windows: its registry entry, or its DLL on PATH; Linux and macOS:
<code>python3.X</code> on PATH, <code>/usr/local</code>, <code>/usr</code>). The environment variables
<code>PHANTOM_COSIM_LIBPYTHON</code>, <code>PHANTOM_COSIM_PYTHONHOME</code> and
<code>PHANTOM_COSIM_PYTHONPATH</code>, or an edited <code>python.txt</code>, choose another; without any
usable Python, <code>fmi2Instantiate</code> fails with a message naming each place looked at.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>min</th>
<th>max</th><th>description</th></tr>
{_variable_rows(description)}
</table>
<h2>Sources</h2><ul>{sources}</ul>
<h2>Reference result</h2>
<p>Files <code>{model}{"_in.csv, " if has_inputs else ""}{model}_ref.csv, {model}_ref.opt</code> in the
project's <code>cross-check</code> folder ({html.escape(options)}). Default parameters
{"and the inputs of the _in.csv file, set at each communication point before the outputs are "
 "read" if has_inputs else ""}.</p>
<img src="reference.png" alt="reference result of {model}">
</body></html>
"""
    write_zip(fmu_path, {**read_zip(fmu_path), "documentation/index.html": page.encode(),
                         "documentation/reference.png": plot.read_bytes()})
