"""The model's equations as C: ``phantom_equations.h`` and ``phantom_equations.c``, written by
tracing the Python model (:mod:`phantom_cosim.model`) with symbols.

What is traced, and so exists once, in Python: the arm's constant combinations, forward
kinematics, the Jacobian, gravity, M11 (for the positive-definiteness check), one RK4 sub-step
of the forward dynamics, the PID law with J^T and gravity feed-forward, the integral update and
a planner segment's motion and position. What the blocks' C files write themselves is control
flow: the sub-step loop, the segment search with its time snap, parameter checks and messages,
with the model's constants (below) taken from Python too.
"""

from __future__ import annotations

import numpy as np

from ...model import integrator, parameters, pid, planner, robot
from .expressions import Expression, c_statements, symbol, symbols, symbols_used, tangents

HEADER_NAME = "phantom_equations.h"
SOURCE_NAME = "phantom_equations.c"
ARM = "PhantomArm"
GENERATED = "/* Written by phantom-cosim's build from the Python model (phantom_cosim.model): do not edit. */"

# Constants of the model that the blocks' control flow uses.
CONSTANTS = {
    "PHANTOM_MIN_SUBSTEP": integrator.MIN_SUBSTEP,
    "PHANTOM_SUBSTEP_SLACK": integrator.SUBSTEP_SLACK,
    "PHANTOM_MAX_SUBSTEPS": integrator.MAX_SUBSTEPS,
    "PHANTOM_SWITCH_TIME_TOLERANCE": planner.SWITCH_TIME_TOLERANCE,
    "PHANTOM_WAYPOINT_CAPACITY": planner.WAYPOINT_CAPACITY,
}


def _c_number(value: float) -> str:
    return ("INFINITY" if value > 0 else "-INFINITY") if np.isinf(value) else repr(float(value))


def _vector(prefix: str, n: int = 3) -> np.ndarray:
    return np.array(symbols(f"{prefix}[{i}]" for i in range(n)), dtype=object)


def _one(values) -> np.ndarray:
    """One configuration as numpy's k-configuration path takes it (k = 1)."""
    return np.array([list(values)], dtype=object)


def _traced_constants() -> dict[str, Expression]:
    """The arm's derived constants (PhantomRobot.__init__) from symbolic parameters."""
    arm = robot.PhantomRobot(parameters.RobotParameters(
        **{name: symbol(f"k->{name}") for name in parameters.ROBOT_PARAMETERS}))
    return {name: value for name, value in vars(arm).items() if isinstance(value, Expression)}


def _kernel_robot(derived: list[str]) -> robot.PhantomRobot:
    """A PhantomRobot whose parameters and derived constants are the C struct's fields."""
    arm = robot.PhantomRobot.__new__(robot.PhantomRobot)
    arm.params = parameters.RobotParameters(**{name: symbol(f"k->{name}") for name in parameters.ROBOT_PARAMETERS})
    for name in derived:
        setattr(arm, name, symbol(f"k->{name}"))
    return arm


def _function(signature: str, assignments: list[tuple[str, object]], comment: str) -> tuple[str, str]:
    body = "\n".join(f"    {line}" for line in c_statements(assignments))
    return f"/* {comment} */\n{signature};", f"{signature} {{\n{body}\n}}"


def _pid(arm: robot.PhantomRobot, gravity: bool) -> list[tuple[str, object]]:
    q = _vector("q")
    jacobian = arm.jacob0(_one(q))[0]
    force, tau = pid.pid_outputs(jacobian, arm.gravload(_one(q))[0] if gravity else None,
                                 _vector("Kp"), _vector("Ki"), _vector("Kd"), _vector("integral"),
                                 _vector("p_ref"), _vector("v_ref"), _vector("p"), _vector("qd"))
    return [(f"F[{i}]", force[i]) for i in range(3)] + [(f"tau[{i}]", tau[i]) for i in range(3)]


def _accel(arm: robot.PhantomRobot):
    """PhantomRobot.accel on the joints' numbers one by one, as the integrator takes it."""
    def accel(*values):
        return tuple(arm.accel(_one(values[0:3]), _one(values[3:6]), _one(values[6:9]))[0])
    return accel


# The plant's continuous state (q, qd) and what it depends on, by their C names.
PLANT_STATE = [f"state[{i}]" for i in range(6)]
PLANT_INPUTS = [f"tau[{i}]" for i in range(3)]


def _state_derivatives(arm: robot.PhantomRobot) -> list[Expression]:
    """d(q, qd)/dt = (qd, accel(q, qd, tau)) at state (q, qd) under torque tau."""
    state, tau = _vector("state", 6), _vector("tau")
    return [*state[3:6], *_accel(arm)(*state, *tau)]


def plant_dependencies() -> tuple[list[list[int]], list[list[int]]]:
    """For each element of d(q, qd)/dt and of the tip p, the indices into (q, qd, tau) of what
    its traced expression reads: the plant's dependencies in ModelStructure, from the trace."""
    known = PLANT_STATE + PLANT_INPUTS
    arm = _kernel_robot(list(_traced_constants()))
    tip = arm.fkine(_one(_vector("state", 6)[0:3]))[0]
    return tuple([sorted(known.index(name) for name in symbols_used(value) if name in known) for value in values]
                 for values in (_state_derivatives(arm), tip))


def _integral_rate() -> list[Expression]:
    """d(integral)/dt: the rate pid.advanced_integral advances the integral at, its tangent in h."""
    integral = pid.advanced_integral(_vector("integral"), _vector("p_ref"), _vector("p"), symbol("h"))
    return tangents(list(integral), {"h": Expression.of(1.0)})


def _variable_names(c_symbols: set[str]) -> list[str]:
    """The block variables ``x[1]`` of the C symbols ``x[0]`` (the parameters k->... left out)."""
    names = []
    for text in sorted(c_symbols):
        base, _, index = text.partition("[")
        if index and not base.startswith("k->"):
            names.append(f"{base}[{int(index.rstrip(']')) + 1}]")
    return names


def controller_dependencies() -> tuple[list[list[str]], dict[str, list[str]]]:
    """What d(integral)/dt reads, element by element, and what each output reads (with or
    without gravity compensation), as variable names, from the traces."""
    arm = _kernel_robot(list(_traced_constants()))
    rates = [_variable_names(symbols_used(rate)) for rate in _integral_rate()]
    outputs: dict[str, set[str]] = {}
    for gravity in (True, False):
        for target, value in _pid(arm, gravity):
            base, _, index = target.partition("[")
            name = f"{base}[{int(index.rstrip(']')) + 1}]"
            outputs.setdefault(name, set()).update(_variable_names(symbols_used(value)))
    return rates, {name: sorted(reads) for name, reads in outputs.items()}


def generate() -> dict[str, str]:
    """File name -> text of the two generated files."""
    constants = _traced_constants()
    arm = _kernel_robot(list(constants))
    q, state = _vector("q"), _vector("state", 6)
    accel = _accel(arm)
    derivatives = _state_derivatives(arm)
    tip = list(arm.fkine(_one(state[0:3]))[0])
    seeds = {name: symbol(f"d{name}") for name in PLANT_STATE + PLANT_INPUTS}
    derivative_tangents = tangents(derivatives, seeds)
    tip_tangents = tangents(tip, seeds)

    substep = integrator.rk4_substep(accel, *state, *_vector("tau"), symbol("dt"))
    s2, c2, s3, c3 = symbols(("s2", "c2", "s3", "c3"))
    length, duration, velocity = planner.segment_motion(_vector("start"), _vector("end"), symbol("speed"))
    position = planner.position_on_segment(_vector("start"), _vector("velocity"), symbol("elapsed"))
    integral = pid.advanced_integral(_vector("integral"), _vector("p_ref"), _vector("p"), symbol("h"))
    arm_arg = f"const {ARM} *k"
    functions = [
        _function(f"void phantom_arm_defaults({ARM} *k)",
                  [(f"k->{name}", default) for name, (default, _, _) in parameters.ROBOT_PARAMETERS.items()],
                  "Every parameter of k at its published value (RobotParameters())."),
        _function(f"void phantom_arm_derive({ARM} *k)", [(f"k->{name}", value) for name, value in constants.items()],
                  "The constant combinations of k's parameters (PhantomRobot.__init__)."),
        _function(f"void phantom_fkine({arm_arg}, const double q[3], double p[3])",
                  [(f"p[{i}]", value) for i, value in enumerate(arm.fkine(_one(q))[0])],
                  "Tip position p (m) at joint angles q (rad): PhantomRobot.fkine."),
        _function(f"void phantom_jacob0({arm_arg}, const double q[3], double J[9])",
                  [(f"J[{3 * i + j}]", arm.jacob0(_one(q))[0][i][j]) for i in range(3) for j in range(3)],
                  "Jacobian d(x, y, z)/d(q1, q2, q3), row by row: PhantomRobot.jacob0."),
        _function(f"void phantom_gravload({arm_arg}, const double q[3], double N[3])",
                  [(f"N[{i}]", value) for i, value in enumerate(arm.gravload(_one(q))[0])],
                  "Gravity torque N(q) (N.m): PhantomRobot.gravload."),
        _function(f"void phantom_m11({arm_arg}, double s2, double c2, double s3, double c3, double *m11)",
                  [("*m11", arm._configuration_terms(s2, c2, s3, c3)[0])],
                  "M11 from the sines and cosines of q2 and q3 (PhantomRobot._configuration_terms)."),
        _function(f"void phantom_rk4_substep({arm_arg}, double state[6], const double tau[3], double dt)",
                  [(f"state[{i}]", value) for i, value in enumerate(substep)],
                  "(q, qd) advanced by one RK4 sub-step dt under torque tau: integrator.rk4_substep."),
        _function(f"void phantom_state_derivatives({arm_arg}, const double state[6], const double tau[3], "
                  "double derivative[6])", [(f"derivative[{i}]", value) for i, value in enumerate(derivatives)],
                  "d(q, qd)/dt = (qd, PhantomRobot.accel(q, qd, tau)) at state (q, qd)."),
        _function(f"void phantom_state_tangents({arm_arg}, const double state[6], const double tau[3], "
                  "const double dstate[6], const double dtau[3], double dderivative[6], double dp[3])",
                  [(f"dderivative[{i}]", 0.0 if value is None else value)
                   for i, value in enumerate(derivative_tangents)]
                  + [(f"dp[{i}]", 0.0 if value is None else value) for i, value in enumerate(tip_tangents)],
                  "The directional derivatives of d(q, qd)/dt and of the tip p = fkine(q) along (dstate, dtau): "
                  "forward mode over the traced phantom_state_derivatives and phantom_fkine."),
        _function("void phantom_advance_integral(double integral[3], const double p_ref[3], const double p[3], "
                  "double h)", [(f"integral[{i}]", value) for i, value in enumerate(integral)],
                  "The PID integral after the error was held h seconds: pid.advanced_integral."),
        _function("void phantom_integral_rate(const double p_ref[3], const double p[3], double rate[3])",
                  [(f"rate[{i}]", value) for i, value in enumerate(_integral_rate())],
                  "d(integral)/dt, the error p_ref - p: the rate of pid.advanced_integral."),
        _function("void phantom_segment_motion(const double start[3], const double end[3], double speed, "
                  "double *length, double *duration, double velocity[3])",
                  [("*length", length), ("*duration", duration)]
                  + [(f"velocity[{i}]", value) for i, value in enumerate(velocity)],
                  "Length, duration and velocity of a planner segment: planner.segment_motion."),
        _function("void phantom_position_on_segment(const double start[3], const double velocity[3], "
                  "double elapsed, double p[3])", [(f"p[{i}]", value) for i, value in enumerate(position)],
                  "The point reached elapsed seconds along a segment: planner.position_on_segment."),
    ]
    pid_signature = (f"void phantom_pid_outputs({arm_arg}, int gravity_compensation, const double q[3], "
                     "const double qd[3], const double p[3], const double p_ref[3], const double v_ref[3], "
                     "const double Kp[3], const double Ki[3], const double Kd[3], const double integral[3], "
                     "double F[3], double tau[3])")
    with_gravity, without = (c_statements(_pid(arm, gravity)) for gravity in (True, False))
    pid_body = "\n".join(["    if (gravity_compensation) {", *(f"        {s}" for s in with_gravity), "    } else {",
                          *(f"        {s}" for s in without), "    }"])
    functions.append((f"/* PID force F and torque tau = J^T F [+ N(q)]: CartesianPidLaw.outputs. */\n{pid_signature};",
                      f"{pid_signature} {{\n{pid_body}\n}}"))
    fields = [*parameters.ROBOT_PARAMETERS, *constants]
    ranges = []
    for name, (_, unit, _) in parameters.ROBOT_PARAMETERS.items():
        lower, upper, inclusive = parameters.allowed_range(name)
        ranges.append(f'    {{"{name}", "{unit}", {_c_number(lower)}, {_c_number(upper)}, {int(inclusive)}, '
                      f'offsetof({ARM}, {name})}},')
    header = "\n".join([
        GENERATED, "#ifndef PHANTOM_EQUATIONS_H", "#define PHANTOM_EQUATIONS_H", "", "#include <stddef.h>", "",
        *(f"#define {name} {value!r}" for name, value in CONSTANTS.items()), "",
        "/* The arm's parameters (RobotParameters) and their constant combinations (PhantomRobot). */",
        f"typedef struct {{\n    double {', '.join(fields)};\n}} {ARM};", "",
        "/* Each parameter's range (model.parameters.allowed_range) and field. */",
        "typedef struct {\n    const char *name, *unit;\n    double lower, upper;\n    int lower_inclusive;\n"
        "    size_t offset;\n} PhantomParameter;",
        f"#define PHANTOM_PARAMETER_COUNT {len(ranges)}",
        "extern const PhantomParameter PHANTOM_PARAMETERS[PHANTOM_PARAMETER_COUNT];", "",
        *(declaration for declaration, _ in functions), "", "#endif", ""])
    source = "\n".join([GENERATED, "#include <math.h>", "", f'#include "{HEADER_NAME}"', "",
                        # What -ffp-contract=off does, for a host that compiles sources/ without it:
                        # gcc ignores the standard pragma (and fuses by default where there is an FMA).
                        "#if defined(__clang__)", "#pragma STDC FP_CONTRACT OFF",
                        "#elif defined(__GNUC__)", '#pragma GCC optimize("fp-contract=off")', "#endif", "",
                        "const PhantomParameter PHANTOM_PARAMETERS[PHANTOM_PARAMETER_COUNT] = {", *ranges, "};", "",
                        "\n\n".join(definition for _, definition in functions), ""])
    return {HEADER_NAME: header, SOURCE_NAME: source}
