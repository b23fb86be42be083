"""Reference results of each FMU in the FMI cross-check layout, and the comparison with them.

``fmus/<block>/cross-check/`` holds ``<Model>_in.csv`` (inputs, for FMUs that have some),
``<Model>_ref.csv`` and ``<Model>_ref.opt`` (StartTime, StopTime, StepSize, RelTol).
Regenerate them with ``python -m phantom_cosim.app.crosscheck``; the references come from
scipy (plant), the PID formula (controller) and the line equation (planner), not from the
FMUs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..fmu.build import BLOCKS, Block
from ..model import DEFAULT_SPEED, DEFAULT_WAYPOINTS, REPORT_KD, REPORT_KI, REPORT_KP, LinePath, PhantomRobot
from ..naming import element_names
from .reference import held_torque_reference

# Comparison tolerance written to the .opt files: |fmu - ref| <= RelTol * (|ref| + scale), with
# scale the column's largest magnitude, so that columns crossing zero are compared sensibly.
REL_TOL = {"PhantomPlant": 1e-6, "CartesianPid": 1e-9, "LinePlanner": 1e-9}


def cross_check_dir(block: Block) -> Path:
    return block.script.parent / "cross-check"


def _plant_reference():
    # Open loop from the plant's default start (at rest on the default task's first waypoint):
    # small torques around the gravity load there, short enough to stay inside the joint
    # limits (the arm is over-counterbalanced and drifts otherwise).
    h, stop = 1e-3, 0.5
    t = np.arange(round(stop / h) + 1) * h
    robot = PhantomRobot()
    q_start = robot.ikine(DEFAULT_WAYPOINTS[0])
    hold = robot.gravload(q_start)
    tau = hold + np.column_stack([0.02 * np.sin(4 * t), 0.005 * np.cos(3 * t), -0.003 * np.sin(2 * t)])
    states = held_torque_reference(robot, q_start, np.zeros(3), tau[:-1], h)
    q, qd = states[:, :3], states[:, 3:]
    p = robot.fkine(q)
    inputs = {"time": t, **dict(zip(element_names("tau"), tau.T))}
    outputs = {"time": t, **dict(zip(element_names("q"), q.T)), **dict(zip(element_names("qd"), qd.T)),
               **dict(zip(element_names("p"), p.T))}
    return inputs, outputs, h, stop


def _controller_reference():
    h, stop = 1e-3, 0.5
    t = np.arange(round(stop / h) + 1) * h
    p_ref = np.column_stack([0.01 * np.sin(5 * t), 0.005 * t, 0.02 * np.cos(3 * t)])
    v_ref = np.column_stack([0.05 * np.cos(5 * t), 0.005 + 0 * t, -0.06 * np.sin(3 * t)])
    q = np.column_stack([0.1 * np.sin(2 * t), 0.05 + 0.1 * t, 0.3 - 0.05 * t])
    qd = np.column_stack([0.2 * np.cos(2 * t), 0.1 + 0 * t, -0.05 + 0 * t])
    robot = PhantomRobot()
    p = robot.fkine(q) + 0.001
    error = p_ref - p
    integral = np.vstack([np.zeros(3), np.cumsum(error[:-1] * h, axis=0)])
    jacobian = robot.jacob0(q)
    rate = v_ref - np.einsum("kij,kj->ki", jacobian, qd)
    force = np.array(REPORT_KP) * error + np.array(REPORT_KI) * integral + np.array(REPORT_KD) * rate
    tau = np.einsum("kji,kj->ki", jacobian, force)  # J^T F
    inputs = {"time": t}
    for name, values in (("p_ref", p_ref), ("v_ref", v_ref), ("p", p), ("q", q), ("qd", qd)):
        inputs.update(zip(element_names(name), values.T))
    outputs = {"time": t, **dict(zip(element_names("F"), force.T)), **dict(zip(element_names("tau"), tau.T))}
    return inputs, outputs, h, stop


def _planner_reference():
    h, stop = 1e-2, 2.5
    t = np.arange(round(stop / h) + 1) * h
    path = LinePath(DEFAULT_WAYPOINTS, DEFAULT_SPEED)
    samples = [path.sample(ti) for ti in t]
    outputs = {"time": t,
               **dict(zip(element_names("p_ref"), np.array([s.p for s in samples]).T)),
               **dict(zip(element_names("v_ref"), np.array([s.v for s in samples]).T)),
               "segment": np.array([s.segment for s in samples], dtype=float),
               "done": np.array([s.done for s in samples], dtype=float)}
    return None, outputs, h, stop


REFERENCES = {"PhantomPlant": _plant_reference, "CartesianPid": _controller_reference,
              "LinePlanner": _planner_reference}


# Regenerated values that differ from the stored ones by no more than round-off (another numpy
# or libm) leave the stored file as it is: a regeneration changes no committed byte then.
ROUND_OFF = 1e-12


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> bool:
    """Write ``columns`` to ``path`` unless it holds the same columns to round-off; whether it wrote."""
    names = list(columns)
    rows = np.column_stack([columns[n] for n in names])
    header = ",".join(f'"{n}"' for n in names)
    if path.is_file():
        lines = path.read_text(encoding="utf-8").splitlines()
        if lines and lines[0] == header:
            try:
                stored = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
            except ValueError:
                stored = None
            if stored is not None and stored.shape == rows.shape and np.allclose(
                    stored, rows, rtol=ROUND_OFF, atol=ROUND_OFF * np.max(np.abs(rows), initial=0.0), equal_nan=True):
                return False
    with open(path, "w", encoding="utf-8", newline="\n") as stream:
        stream.write(header + "\n")
        np.savetxt(stream, rows, fmt="%.17g", delimiter=",")
    return True


def write_reference(block: Block, folder: Path | None = None) -> list[Path]:
    """Write the block's _in.csv, _ref.csv and _ref.opt into ``folder`` (its cross-check folder
    by default); returns the files written (a CSV equal to round-off is left as it is)."""
    inputs, outputs, h, stop = REFERENCES[block.model]()
    folder = cross_check_dir(block) if folder is None else Path(folder)
    folder.mkdir(exist_ok=True)
    written = []
    for suffix, columns in (("_in.csv", inputs), ("_ref.csv", outputs)):
        if columns is not None and _write_csv(folder / f"{block.model}{suffix}", columns):
            written.append(folder / f"{block.model}{suffix}")
    options = folder / f"{block.model}_ref.opt"
    text = f"StartTime, 0.0\nStopTime, {stop!r}\nStepSize, {h!r}\nRelTol, {REL_TOL[block.model]!r}\n"
    if not options.is_file() or options.read_text() != text:
        options.write_text(text)
        written.append(options)
    return written


def read_options(block: Block) -> dict[str, float]:
    options = {}
    for line in (cross_check_dir(block) / f"{block.model}_ref.opt").read_text().splitlines():
        key, _, value = line.partition(",")
        options[key.strip()] = float(value)
    return options


def simulate_like_reference(block: Block, fmu_path: Path) -> np.ndarray:
    """Outputs of the FMU at every row of the reference: inputs of row k set, outputs read,
    then doStep(t_k, StepSize).

    fmpy's simulate_fmu reads outputs right after doStep, before the next inputs are set,
    which lags a direct-feedthrough FMU (the controller) by one step; this order does not.
    """
    from fmpy.util import read_csv

    from ..master.single_fmu import SingleFmu

    options = read_options(block)
    folder = cross_check_dir(block)
    reference = read_csv(folder / f"{block.model}_ref.csv")
    input_path = folder / f"{block.model}_in.csv"
    inputs = read_csv(input_path) if input_path.exists() else None
    names = [n for n in reference.dtype.names if n != "time"]
    h = options["StepSize"]
    fmu = SingleFmu(fmu_path, start_time=options["StartTime"], instance_name=block.component)
    rows = np.empty((len(reference), len(names)))
    try:
        for k, t in enumerate(reference["time"]):
            if inputs is not None:
                for name in inputs.dtype.names[1:]:
                    fmu.set(name, inputs[name][k])
            rows[k] = [fmu.get(name) for name in names]
            if k + 1 < len(reference):
                fmu.step(t, h)
    finally:
        fmu.close()
    return rows


def compare_with_reference(block: Block, fmu_path: Path) -> dict[str, float]:
    """Per output, the worst |fmu - ref| / (RelTol * (|ref| + scale)): a value <= 1 passes."""
    from fmpy.util import read_csv

    options = read_options(block)
    reference = read_csv(cross_check_dir(block) / f"{block.model}_ref.csv")
    names = [n for n in reference.dtype.names if n != "time"]
    result = simulate_like_reference(block, fmu_path)
    ratios = {}
    for i, name in enumerate(names):
        ref = reference[name]
        bound = options["RelTol"] * (np.abs(ref) + np.max(np.abs(ref)) + 1e-300)
        ratios[name] = float(np.max(np.abs(result[:, i] - ref) / bound))
    return ratios


def main() -> None:
    for block in BLOCKS:
        written = write_reference(block)
        print(f"{cross_check_dir(block)}: " + (", ".join(path.name for path in written) + " written" if written
                                                 else "unchanged (equal to round-off)"))


if __name__ == "__main__":
    main()
