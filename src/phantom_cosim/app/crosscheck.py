"""Reference results of each FMU in the FMI cross-check layout, and the comparison with them.

``fmus/<block>/cross-check/`` holds ``<Model>_in.csv`` (inputs, for FMUs that have some),
``<Model>_ref.csv`` and ``<Model>_ref.opt`` (StartTime, StopTime, StepSize, RelTol) of the FMI 2.0
FMUs; their references come from scipy (plant), the PID formula (controller) and the line
equation (planner), not from the FMUs. ``cross-check/3.0/`` holds the same three files of the
FMI 3.0 FMU: the same inputs and options, and as reference what that FMU computes on them. The
rules name a column by the variable's name in the model description, an array's element as
``q[1]`` (the rules' CSV example, and the Reference-FMUs' FMI 3.0 ``LinearTransform_ref.csv``), so
both versions' files have the same columns. Regenerate them with
``python -m phantom_cosim.app.crosscheck`` (which builds the FMI 3.0 FMUs unless up to date).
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


FMI_VERSIONS = ("2.0", "3.0")
# The cross-check rules' limits (FMI-CROSS-CHECK-RULES.md, appendix B): a CSV of at most 1 MB.
MAX_CSV_BYTES = 1_000_000


def cross_check_dir(block: Block, fmi_version: str = "2.0") -> Path:
    """The block's cross-check files of ``fmi_version``'s FMUs."""
    folder = block.script.parent / "cross-check"
    return folder if fmi_version == "2.0" else folder / fmi_version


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


def write_reference(block: Block, folder: Path | None = None, fmu_path: Path | None = None) -> list[Path]:
    """Write the block's _in.csv, _ref.csv and _ref.opt into ``folder`` (its FMI 2.0 cross-check
    folder by default); with ``fmu_path``, the FMI 2.0 files' inputs and options and as reference
    that FMU's outputs on them (the FMI 3.0 files). Returns the files written (a CSV equal to
    round-off is left as it is)."""
    if fmu_path is None:
        inputs, outputs, h, stop = REFERENCES[block.model]()
    else:
        source = cross_check_dir(block)
        options = read_options(block, source)
        inputs = _read_columns(source / f"{block.model}_in.csv")
        times = _read_columns(source / f"{block.model}_ref.csv")
        rows = simulate_like_reference(block, fmu_path, source)
        outputs = {"time": times.pop("time"), **dict(zip(times, rows.T))}
        h, stop = options["StepSize"], options["StopTime"]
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


def read_options(block: Block, folder: Path | None = None) -> dict[str, float]:
    options = {}
    folder = cross_check_dir(block) if folder is None else Path(folder)
    for line in (folder / f"{block.model}_ref.opt").read_text().splitlines():
        key, _, value = line.partition(",")
        options[key.strip()] = float(value)
    return options


def _read_columns(path: Path) -> dict[str, np.ndarray] | None:
    """A cross-check CSV's columns by name; None if there is no such file."""
    from fmpy.util import read_csv

    if not path.exists():
        return None
    table = read_csv(path)
    return {name: table[name] for name in table.dtype.names}


def simulate_like_reference(block: Block, fmu_path: Path, folder: Path | None = None) -> np.ndarray:
    """Outputs of the FMU at every row of the reference in ``folder`` (the FMI 2.0 cross-check
    folder by default): inputs of row k set, outputs read, then doStep(t_k, StepSize).

    fmpy's simulate_fmu reads outputs right after doStep, before the next inputs are set,
    which lags a direct-feedthrough FMU (the controller) by one step; this order does not.
    """
    from ..master.single_fmu import SingleFmu

    folder = cross_check_dir(block) if folder is None else Path(folder)
    options = read_options(block, folder)
    reference = _read_columns(folder / f"{block.model}_ref.csv")
    times, names = reference.pop("time"), list(reference)
    inputs = _read_columns(folder / f"{block.model}_in.csv") or {"time": None}
    h = options["StepSize"]
    fmu = SingleFmu(fmu_path, start_time=options["StartTime"], instance_name=block.component)
    rows = np.empty((len(times), len(names)))
    try:
        for k, t in enumerate(times):
            for name in list(inputs)[1:]:
                fmu.set(name, inputs[name][k])
            rows[k] = [fmu.get(name) for name in names]
            if k + 1 < len(times):
                fmu.step(t, h)
    finally:
        fmu.close()
    return rows


def compare_with_reference(block: Block, fmu_path: Path, folder: Path | None = None) -> dict[str, float]:
    """Per output, the worst |fmu - ref| / (RelTol * (|ref| + scale)): a value <= 1 passes."""
    folder = cross_check_dir(block) if folder is None else Path(folder)
    options = read_options(block, folder)
    reference = _read_columns(folder / f"{block.model}_ref.csv")
    names = [n for n in reference if n != "time"]
    result = simulate_like_reference(block, fmu_path, folder)
    ratios = {}
    for i, name in enumerate(names):
        ref = reference[name]
        bound = options["RelTol"] * (np.abs(ref) + np.max(np.abs(ref)) + 1e-300)
        ratios[name] = float(np.max(np.abs(result[:, i] - ref) / bound))
    return ratios


def cross_check_problems(block: Block, fmu_path: Path, folder: Path) -> list[str]:
    """What the FMI cross-check's checks of an exported FMU find in its files in ``folder``: fmpy's
    (``fmpy.cross_check.validate_vendor_repo.validate_test_fmu``: the model description against
    the schema, the .opt, each CSV's time and names), with the names an FMU's scalars, an FMI 3.0
    array's elements ``q[1]`` (fmpy's own check compares with the array's name), and the rules'
    1 MB limit and input-only _in.csv."""
    from fmpy import read_model_description
    from fmpy.cross_check.validate_vendor_repo import read_csv
    from fmpy.util import read_ref_opt_file

    from ..master.ssp.components import read_component

    folder = Path(folder)
    try:
        description = read_model_description(str(fmu_path), validate=True)
    except Exception as error:  # fmpy raises lxml, zipfile and its own exceptions
        return [f"Error in {fmu_path}. {error}"]
    if description.coSimulation is None:
        return [f"{fmu_path} does not support co-simulation"]
    variables = read_component(block.component, Path(fmu_path), Path(fmu_path).name).variables
    problems = []
    try:
        read_ref_opt_file(str(folder / f"{block.model}_ref.opt"))
    except Exception as error:  # fmpy raises Exception with the reason
        problems.append(f"Error in {folder / f'{block.model}_ref.opt'}. {error}")
    for suffix, allowed in (("_in.csv", {n for n, v in variables.items() if v.causality == "input"}),
                            ("_ref.csv", set(variables))):
        path = folder / f"{block.model}{suffix}"
        if suffix == "_in.csv" and not path.is_file():
            continue
        if path.is_file() and path.stat().st_size > MAX_CSV_BYTES:
            problems.append(f"{path} is larger than 1 MB ({path.stat().st_size} bytes)")
        try:
            read_csv(str(path), variable_names=sorted(allowed))
        except Exception as error:  # fmpy raises Exception naming the column
            problems.append(f"Error in {path}. {error}")
    return problems


def main() -> None:
    from ..fmu.build import DEFAULT_BUILD_DIR, build_all

    written = {block: write_reference(block) for block in BLOCKS}
    build_all(DEFAULT_BUILD_DIR, force=False)
    for block in BLOCKS:
        written[block] += write_reference(block, cross_check_dir(block, "3.0"),
                                          DEFAULT_BUILD_DIR / "fmi3" / block.fmu_name)
    for block, paths in written.items():
        print(f"{cross_check_dir(block)}: " + (", ".join(str(path.relative_to(cross_check_dir(block)))
                                                          for path in paths) + " written"
                                                 if paths else "unchanged (equal to round-off)"))


if __name__ == "__main__":
    main()
