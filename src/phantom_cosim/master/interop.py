"""Running the same .ssp with other masters: fmpy's ``simulate_ssp`` and libcosimpy.

fmpy's ``simulate_ssp`` ignores the .ssp's parameter bindings and DefaultExperiment, so
:func:`fmpy_parameter_set` hands it the values the .ssv files (and any overrides) define.
libcosimpy applies the .ssv bindings itself; overrides go in as initial values.
"""

from __future__ import annotations

import numpy as np

from .ssp import System


def fmpy_parameter_set(values: dict[str, dict[str, object]]):
    """An fmpy ParameterSet with every value as ``component.variable`` and a typed value.

    Typed values matter: fmpy converts a Boolean with ``value != 0.0``, so the SSV text
    ``"false"`` would become True.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet

    parameters = [Parameter(name=f"{component}.{name}", value=value)
                  for component, assigned in values.items() for name, value in assigned.items()]
    return ParameterSet(name="phantom-cosim", parameters=parameters)


def run_fmpy_ssp(system: System, values: dict[str, dict[str, object]], stop_time: float,
                 step: float) -> np.ndarray:
    """fmpy's Jacobi master on the .ssp; returns its structured result array."""
    from fmpy.ssp.simulation import simulate_ssp

    return simulate_ssp(str(system.ssp_path), start_time=system.start_time, stop_time=stop_time,
                        step_size=step, parameter_set=fmpy_parameter_set(values))


def run_libcosim(system: System, overrides: dict[str, dict[str, object]], stop_time: float,
                 step: float, record: list[str], on_step=None) -> dict[str, np.ndarray]:
    """libcosim's fixed-step master on the .ssp as it is; ``record`` names ``component.variable``.

    ``overrides`` are applied as initial values on top of the .ssv bindings libcosim reads.
    Returns ``time`` and each recorded variable after every step; ``on_step`` is called after
    each step (the benchmark times steps with it).
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    nanoseconds = 1e9
    execution = CosimExecution.from_ssp_file(str(system.ssp_path), step_size=int(round(step * nanoseconds)))
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    references = {
        name: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
        for name, i in index.items()}
    for component, assigned in overrides.items():
        variables = system.components[component].variables
        for name, value in assigned.items():
            vr = references[component][name]
            setter = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
                      "Boolean": execution.boolean_initial_value}[variables[name].type]
            setter(index[component], vr, value)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    n_steps = int(round((stop_time - system.start_time) / step))
    rows = {"time": system.start_time + step * np.arange(1, n_steps + 1)}
    for key in record:
        rows[key] = np.empty(n_steps)
    for k in range(n_steps):
        execution.step()
        if on_step is not None:
            on_step()
        for key in record:
            component, name = key.split(".", 1)
            rows[key][k] = observer.last_real_values(index[component], [references[component][name]])[0]
    del execution  # frees the FMUs and libcosim's unzip folders
    return rows
