"""phantom-cosim check: a test bench for an FMU that stands in for the planner, the controller
or the plant.

Three groups of checks, each a line with pass, fail or report and its numbers:

- FMI: fmpy's validation; instantiation, outputs in Initialization Mode (finite), steps and a
  clean terminate and free; a state saved, stepped past and restored gives the same outputs bit
  for bit (and so does a serialized one) when the FMU says it can; a set of an output and of a
  fixed parameter after initialization are refused;
- the role's reference: the block's cross-check inputs against its reference outputs within the
  `.opt` tolerance (a block with behaviour of its own is expected to differ: with
  ``interface_only`` this is reported, not judged);
- the closed loop with the project's other two blocks on the default task and the held-out one:
  the run completes, the task completes, the torque stays within the actuator limits and the arm
  within its joint limits; the figures stand next to the reference block's.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from ..fmu.build import BLOCKS
from ..master.instances import FMI2_ERROR
from .metrics import TIP_DISTANCE_LABEL, TRACKING_ERROR_DEFINITION, tracking_error_m
from .roles import ROLE_CONNECTORS
from .tune import DEFAULT_VALIDATION

ROLE_BLOCKS = {block.component: block for block in BLOCKS}
SANITY_STEPS = 20
STEP = 1e-3


@dataclass
class Check:
    name: str
    status: str  # "pass", "fail" or "report" (shown, not judged)
    detail: str
    numbers: dict = field(default_factory=dict)


def guess_role(fmu_path: Path) -> str | None:
    """The role whose connectors the FMU has (FMI 3.0 arrays seen as their elements), when
    exactly one fits; else the role of its model name."""
    component = _component(Path(fmu_path), "candidate")
    names = {causality: {v.name for v in component.of_causality(causality)} for causality in ("input", "output")}
    fitting = [role for role, (inputs, outputs) in ROLE_CONNECTORS.items()
               if inputs <= names["input"] and outputs <= names["output"]]
    if len(fitting) != 1:
        fitting = [role for role, block in ROLE_BLOCKS.items() if component.model_identifier == block.model]
    return fitting[0] if len(fitting) == 1 else None


def _guarded(name: str, run) -> Check:
    """``run()`` gives (status, detail, numbers); what it raises fails the check, named."""
    try:
        return Check(name, *run())
    except Exception as error:
        return Check(name, "fail", f"{type(error).__name__}: {error}")


def _validation(fmu_path: Path):
    from .validation import validation_problems

    problems = validation_problems(fmu_path)
    return ("pass" if not problems else "fail", "; ".join(problems) or "fmpy finds no problem",
            {"problems": len(problems)})


def _component(fmu_path: Path, role: str):
    from ..master.ssp.components import read_component

    return read_component(role, fmu_path, fmu_path.name)


def _initialized(fmu_path: Path, role: str):
    """An instance through Initialization Mode; the outputs read there."""
    from ..master.instances import FmuInstance

    component = _component(fmu_path, role)
    instance = FmuInstance(component)
    try:
        if component.fmi_version == "3.0":
            instance.fmu.enterInitializationMode(startTime=0.0)
        else:
            instance.fmu.setupExperiment(startTime=0.0)
            instance.fmu.enterInitializationMode()
        outputs = {v.name: instance.get(v) for v in component.of_causality("output")}
        instance.fmu.exitInitializationMode()
    except Exception:
        instance.status = FMI2_ERROR  # freed without terminate
        instance.close()
        raise
    return component, instance, outputs


def _outputs(component, instance) -> list:
    return [instance.get(v) for v in component.of_causality("output")]


def _life_cycle(fmu_path: Path, role: str):
    component, instance, outputs = _initialized(fmu_path, role)
    try:
        for k in range(SANITY_STEPS):
            instance.fmu.doStep(k * STEP, STEP)
        after = _outputs(component, instance)
    finally:
        instance.close()
    bad = [name for name, value in outputs.items() if not math.isfinite(float(value))]
    bad += [v.name for v, value in zip(component.of_causality("output"), after) if not math.isfinite(float(value))]
    if bad:
        return "fail", f"outputs not finite: {', '.join(sorted(set(bad)))}", {}
    return ("pass", f"{len(outputs)} outputs finite in Initialization Mode and after {SANITY_STEPS} steps; "
            "terminated and freed", {"outputs": len(outputs)})


def _capabilities(fmu_path: Path) -> tuple[bool, bool]:
    from ..master.ssp.components import model_description

    description = model_description(fmu_path)
    interface = description.coSimulation or description.modelExchange  # the one the master runs it by
    return (bool(getattr(interface, "canGetAndSetFMUstate", False)),
            bool(getattr(interface, "canSerializeFMUstate", False)))


def _state(fmu_path: Path, role: str):
    can_get_and_set, can_serialize = _capabilities(fmu_path)
    if not can_get_and_set:
        return "report", "the FMU does not claim canGetAndSetFMUstate: not tried", {}
    component, instance, _ = _initialized(fmu_path, role)
    fmu = instance.fmu
    try:
        for k in range(SANITY_STEPS // 2):
            fmu.doStep(k * STEP, STEP)
        state = fmu.getFMUState()
        serialized = fmu.serializeFMUState(state) if can_serialize else None

        def onwards() -> list:
            for k in range(SANITY_STEPS // 2, SANITY_STEPS):
                fmu.doStep(k * STEP, STEP)
            return _outputs(component, instance)
        first = onwards()
        fmu.setFMUState(state)
        again = onwards()
        restored = None
        if serialized is not None:
            fmu.setFMUState(fmu.deserializeFMUState(serialized))
            restored = onwards()
        fmu.freeFMUState(state)
    finally:
        instance.close()
    same = [a == b for a, b in zip(first, again)]
    if restored is not None:
        same += [a == b for a, b in zip(first, restored)]
    how = "saved and serialized" if serialized is not None else "saved"
    if not all(same):
        return "fail", f"a state {how} and restored gives other outputs after {SANITY_STEPS // 2} steps", {}
    return "pass", f"a state {how} and restored gives the same outputs bit for bit", {}


def _refused(fmu_path: Path, role: str, variable_of) -> tuple[str, str, dict] | None:
    """A set that FMI forbids, on a fresh initialized instance: refused (an error status)? None
    when the FMU has no such variable."""
    component, instance, _ = _initialized(fmu_path, role)
    variable = variable_of(component)
    if variable is None:
        instance.close()
        return None
    try:
        instance.set(variable, instance.get(variable))
    except Exception:
        instance.status = FMI2_ERROR  # freed without terminate, as FMI allows after an error
        instance.close()
        return "pass", f"setting {variable.name} after initialization is refused", {}
    instance.close()
    return "fail", f"setting {variable.name} ({variable.causality}, {variable.variability}) after initialization " \
                   "is accepted", {}


def _forbidden_sets(fmu_path: Path, role: str):
    results = [_refused(fmu_path, role, lambda c: next(iter(c.of_causality("output")), None)),
               _refused(fmu_path, role, lambda c: next((v for v in c.of_causality("parameter")
                                                         if v.variability == "fixed"), None))]
    results = [r for r in results if r is not None]
    status = "pass" if all(r[0] == "pass" for r in results) else "fail"
    return status, "; ".join(r[1] for r in results), {}


def _reference(fmu_path: Path, role: str, interface_only: bool):
    from .crosscheck import compare_with_reference

    ratios = compare_with_reference(ROLE_BLOCKS[role], fmu_path)
    worst = max(ratios, key=ratios.get)
    within = ratios[worst] <= 1.0
    detail = (f"worst output {worst}: {ratios[worst]:.3g} of the tolerance (1 or less passes)"
              + ("" if within or not interface_only else "; a block of its own behaviour may differ"))
    status = "report" if interface_only else ("pass" if within else "fail")
    return status, detail, {"ratio_to_tolerance": ratios}


LOOP_FIGURES = ("completion_time_s", "error_mean_abs_m", "error_max_abs_m", "tau_peak_abs_Nm",
                "joint_limit_margin_min_rad")


def closed_loop(ssp: Path, fmus: dict, waypoints=None, own_parameters: str | None = None):
    """The result and metrics of the loop on the default task (``waypoints`` None) or another,
    and the parameters the system sets on the replaced component over its FMU's start values;
    the component named ``own_parameters`` keeps its own (the system's bindings of it dropped)."""
    from ..master.run import run_system
    from ..master.ssp import load_system
    from .metrics import compute_metrics
    from .scenario import stop_time_for, task_values

    with load_system(ssp, fmus) as system:
        overridden = [name for role in fmus for name in system.components[role].bound_over_starts()]
        if own_parameters is not None:
            system.components[own_parameters].bindings.clear()
        values = task_values(system, {}, waypoints)
        result = run_system(system, values, stop_time=stop_time_for(system, values))
    return result, compute_metrics(result), overridden


def _loop_check(candidate, reference, own_parameters: bool) -> tuple[str, str, dict]:
    (result, metrics, overridden), (_, expected, _) = candidate, reference
    figures = {key: {"candidate": metrics.get(key), "reference": expected.get(key)} for key in LOOP_FIGURES}
    problems = []
    if not result.complete:
        problems.append(f"the run failed: {result.error}")
    if metrics.get("completion_time_s") is None:
        problems.append("the task does not complete (the tip never stays within 2 mm of the last waypoint)")
    if any(metrics.get("tau_limit_exceeded") or ()):
        peaks = ", ".join(f"{value:.3f}" for value in metrics["tau_peak_abs_Nm"])
        limits = ", ".join(f"{value:.3f}" for value in metrics["tau_limit_Nm"])
        problems.append(f"peak torques {peaks} N.m past the limits {limits} N.m")
    if metrics.get("joint_limits_left"):
        problems.append("the arm leaves its joint limits")
    tracking = tracking_error_m(metrics["error_mean_abs_m"]) * 1e3 if metrics.get("error_mean_abs_m") else float("nan")
    reference_tracking = tracking_error_m(expected["error_mean_abs_m"]) * 1e3
    summary = (f"completion {metrics.get('completion_time_s')} s (reference {expected.get('completion_time_s')} s), "
               f"tracking error {tracking:.3f} mm (reference {reference_tracking:.3f} mm)")
    if own_parameters:
        summary += "; with the FMU's own parameter values (the system's bindings of it dropped)"
    elif overridden:
        summary += (f"; the system's parameter sets give {', '.join(overridden)} other values than the FMU's "
                    "start values (--interface-only runs it with its own)")
    return ("fail" if problems else "pass"), "; ".join(problems) or summary, figures


def check_plan(fmu_path: Path, role: str, ssp: Path, interface_only: bool = False) -> list[tuple[str, Callable]]:
    """Every check of the FMU in ``role``, in order: (name, run); ``run()`` gives its Check and,
    for a closed loop, its (task, (candidate, reference)) results, else None."""
    fmu_path = Path(fmu_path)

    def guarded(name: str, run) -> Callable:
        return lambda: (_guarded(name, run), None)

    def loop(task: str, waypoints) -> Callable:
        def run():
            try:
                runs = (closed_loop(ssp, {role: fmu_path}, waypoints, role if interface_only else None),
                        closed_loop(ssp, {}, waypoints))
            except Exception as error:
                return Check(f"closed loop: {task}", "fail", f"{type(error).__name__}: {error}"), None
            return Check(f"closed loop: {task}", *_loop_check(*runs, interface_only)), (task, runs)
        return run

    named = [("fmi: fmpy validation", lambda: _validation(fmu_path)),
             ("fmi: instantiate, initialize, step, terminate, free", lambda: _life_cycle(fmu_path, role)),
             ("fmi: state save and restore", lambda: _state(fmu_path, role)),
             ("fmi: forbidden sets refused", lambda: _forbidden_sets(fmu_path, role))]
    plan = [(name, guarded(name, run)) for name, run in named]
    plan.append((f"interface: fits the system as the {role}", lambda: (_interface(fmu_path, role, ssp), None)))
    reference = f"reference: the {ROLE_BLOCKS[role].model} cross-check"
    plan.append((reference, guarded(reference, lambda: _reference(fmu_path, role, interface_only))))
    plan += [(f"closed loop: {task}", loop(task, waypoints))
             for task, waypoints in (("default task", None), ("held-out task", DEFAULT_VALIDATION))]
    return plan


def _interface(fmu_path: Path, role: str, ssp: Path) -> Check:
    from ..master.ssp import ReplacementError, SystemDescriptionError, load_system

    name = f"interface: fits the system as the {role}"
    try:
        with load_system(ssp, {role: fmu_path}) as system:
            at_start = [name for name in system.inputs_at_start if name.startswith(f"{role}.")]
            said = ([f"inputs left at their start values: {', '.join(at_start)}"] if at_start else []) + [
                f"converted: {conversion}" for conversion in system.unit_conversions]
    except (ReplacementError, SystemDescriptionError) as error:
        return Check(name, "fail", str(error))
    return Check(name, "pass", "; ".join(["every connector the system connects, with its causality, type and unit",
                                          *said]),
                 {"inputs_at_start": at_start, "unit_conversions": system.unit_conversions})


def run_plan(plan: list[tuple[str, Callable]], first: int = 0,
             starting: Callable[[int], None] = lambda index: None) -> Iterator[tuple[int, Check, tuple | None]]:
    """(index, Check, loop results or None) of each check of the plan from ``first`` on, as each
    is made (``starting(index)`` before); none after a failed interface check (the loops need the
    FMU to fit)."""
    for index in range(first, len(plan)):
        starting(index)
        check, loop = plan[index][1]()
        yield index, check, loop
        if check.name.startswith("interface") and check.status == "fail":
            return


def run_checks(fmu_path: Path, role: str, ssp: Path, interface_only: bool = False) -> tuple[list[Check], dict]:
    """Every check of the FMU in ``role``, in this process; also the closed-loop results (task ->
    (candidate, reference)) for the figure."""
    checks, loops = [], {}
    for _, check, loop in run_plan(check_plan(fmu_path, role, ssp, interface_only)):
        checks.append(check)
        if loop is not None:
            loops[loop[0]] = loop[1]
    return checks, loops


def write_check_report(checks: list[Check], loops: dict, fmu_path: Path, role: str, out_dir: Path) -> list[Path]:
    """check.json and check.png (the loops' tip error and torque, candidate against reference)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import save_figure, write_atomically
    from .metrics import plant_limits
    from .plots import ACTUAL_STYLE, DESIRED_STYLE, LIMIT_STYLE
    from .roles import role_vector, roles_of

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = {"fmu": str(fmu_path), "role": role, "passed": all(c.status != "fail" for c in checks),
              "checks": [c.__dict__ for c in checks], "tracking_error": TRACKING_ERROR_DEFINITION}
    write_atomically(out_dir / "check.json", json.dumps(report, indent=2, default=float) + "\n")
    written = [out_dir / "check.json"]
    if loops:
        figure, axes = plt.subplots(len(loops), 2, figsize=(11, 3.6 * len(loops)), squeeze=False)
        # The candidate wide below, the reference thin and dashed on top: both show where they coincide.
        for row, (task, ((candidate, *_), (reference, *_))) in zip(axes, loops.items()):
            for result, label, style in ((candidate, Path(fmu_path).name, ACTUAL_STYLE),
                                         (reference, "reference", DESIRED_STYLE)):
                error = role_vector(result, "planner", "p_ref") - role_vector(result, "plant", "p")
                row[0].plot(result.time, np.linalg.norm(error, axis=1) * 1e3, label=label, **style)
                torque = role_vector(result, "controller", "tau")
                for joint in range(3):
                    joint_style = style | ({"color": f"C{joint}"} if result is candidate else {})
                    row[1].plot(result.time, torque[:, joint], **joint_style,
                                label=f"joint {joint + 1}" if result is candidate else
                                "reference" if joint == 0 else None)
            _, tau_max = plant_limits(candidate.parameters.get(roles_of(candidate.system)["plant"], {}))
            limits_label = f"+-tau_max ({', '.join(f'{limit:.3g}' for limit in tau_max)} N.m)"
            for k, limit in enumerate(sorted({float(limit) for limit in tau_max})):  # joints may share one
                for sign in (-1.0, 1.0):
                    row[1].axhline(sign * limit, **LIMIT_STYLE, label=limits_label if k == 0 and sign > 0 else None)
            row[0].set_ylabel(f"{task}\n{TIP_DISTANCE_LABEL}")
            row[1].set_ylabel("tau (N.m)")
            row[1].legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
            for ax in row:
                ax.grid(True, alpha=0.3)
                ax.set_xlabel("time (s)")
            row[0].legend(fontsize="small")
        figure.suptitle(f"{Path(fmu_path).name} as the {role}: closed loop against the reference block")
        figure.tight_layout()
        written.append(save_figure(figure, out_dir / "check.png", dpi=100))
        plt.close(figure)
    return written


def check_lines(checks: list[Check]) -> str:
    width = max(len(c.name) for c in checks)
    lines = [f"{c.status.upper():6} {c.name:{width}}  {c.detail}" for c in checks]
    if any("tracking error" in c.detail for c in checks):
        lines.append(f"(tracking error: {TRACKING_ERROR_DEFINITION})")
    return "\n".join(lines)
