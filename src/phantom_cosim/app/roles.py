"""The parts of the PHANToM loop that metrics, plots and task checks look for in a system.

A role (planner, controller, plant) is played by the one component whose FMU has the model's
name, else by the one component that has the role's connectors (a replacement FMU of another
name): the master itself knows no roles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..master.results import SimulationResult
    from ..master.ssp import System

ROLE_MODELS = {"planner": "LinePlanner", "controller": "CartesianPid", "plant": "PhantomPlant"}
# role -> (inputs, outputs) a component in that role has
ROLE_CONNECTORS = {"planner": (set(), {"p_ref[1]", "v_ref[1]", "done"}),
                   "controller": ({"p_ref[1]", "p[1]"}, {"F[1]", "tau[1]"}),
                   "plant": ({"tau[1]"}, {"q[1]", "p[1]"})}


class MissingRoleError(ValueError):
    """The system has no single component in a role that metrics or plots need."""


def role_players(system: System, role: str) -> list[str]:
    """The components that could play ``role``: those of the model's name, else those with the
    role's connectors."""
    playing = [name for name, c in system.components.items() if c.model_identifier == ROLE_MODELS[role]]
    if not playing:
        inputs, outputs = ROLE_CONNECTORS[role]
        playing = [name for name, c in system.components.items()
                   if inputs <= {v.name for v in c.of_causality("input")}
                   and outputs <= {v.name for v in c.of_causality("output")}]
    return playing


def roles_of(system: System | None) -> dict[str, str]:
    """Role -> component name, for each role exactly one component plays; without a system
    (rows from elsewhere), the components are named after their roles."""
    if system is None:
        return {role: role for role in ROLE_MODELS}
    roles = {}
    for role in ROLE_MODELS:
        playing = role_players(system, role)
        if len(playing) == 1:
            roles[role] = playing[0]
    return roles


def require_roles(system: System, what: str) -> None:
    """Refuse a system in which a role is played by no component or by several: ``what`` (a
    sweep, a tuning) needs the metrics of one loop."""
    for role, model in ROLE_MODELS.items():
        playing = role_players(system, role)
        if len(playing) != 1:
            found = f"{len(playing)}: {', '.join(playing)}" if playing else "none"
            raise MissingRoleError(f"{what} needs exactly one {model} component (the {role}); the system has "
                                   f"{found}")


def role_component(roles: dict[str, str], role: str) -> str:
    if role not in roles:
        raise MissingRoleError(f"metrics and plots need exactly one {ROLE_MODELS[role]} component (the {role}); "
                               f"this system has {'none' if not roles else 'only ' + ', '.join(roles)}")
    return roles[role]


def role_vector(result: SimulationResult, role: str, name: str, n: int = 3) -> np.ndarray:
    """``name[1]``..``name[n]`` of the component that plays ``role`` in the result's system."""
    return result.vector(f"{role_component(roles_of(result.system), role)}.{name}", n)
