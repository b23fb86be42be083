"""CVode (SUNDIALS' variable-order BDF integrator, the build fmpy ships) over a Model Exchange
FMU's continuous states, with root finding on its event indicators.

The right-hand side and the root function are Python callbacks into the FMU. An exception in
one of them cannot cross CVode: it is kept, the callback returns CVode's "unrecoverable"
status, and :meth:`CVodeIntegrator.advance` raises it again once CVode has returned.
"""

from __future__ import annotations

import ctypes

import numpy as np
from fmpy.sundials.cvode import (
    CV_BDF,
    CV_NORMAL,
    CV_ROOT_RETURN,
    CVode,
    CVodeCreate,
    CVodeFree,
    CVodeGetRootInfo,
    CVodeInit,
    CVodeReInit,
    CVodeRootInit,
    CVodeSetMaxNumSteps,
    CVodeSetNoInactiveRootWarn,
    CVodeSVtolerances,
    CVRhsFn,
    CVRootFn,
)
from fmpy.sundials.cvode_ls import CVodeSetLinearSolver
from fmpy.sundials.libraries import sundials_core, sundials_cvode
from fmpy.sundials.nvector_serial import NV_DATA_S, N_VDestroy_Serial, N_VNew_Serial
from fmpy.sundials.sundials_context import SUNContext_Create, SUNContext_PushErrHandler
from fmpy.sundials.sundials_types import SUN_COMM_NULL, SUNContext, SUNErrHandlerFn
from fmpy.sundials.sunlinsol_dense import SUNLinSol_Dense
from fmpy.sundials.sunmatrix_dense import SUNDenseMatrix

CV_SUCCESS = 0
_UNRECOVERABLE = -1  # a callback's return that makes CVode stop with an error
# Internal steps CVode may take to reach one target: a communication step of a stiff model
# may need thousands; without a bound a model that chatters would never return.
MAX_STEPS_PER_TARGET = 100_000

# What fmpy's bindings leave out: the stop time (CVode does not step past a time event, where
# the right-hand side may jump) and the destructors.
_set_stop_time = sundials_cvode.CVodeSetStopTime
_set_stop_time.argtypes = [ctypes.c_void_p, ctypes.c_double]
_matrix_destroy = sundials_core.SUNMatDestroy
_matrix_destroy.argtypes = [ctypes.c_void_p]
_solver_free = sundials_core.SUNLinSolFree
_solver_free.argtypes = [ctypes.c_void_p]
_context_free = sundials_core.SUNContext_Free
_context_free.argtypes = [ctypes.POINTER(ctypes.c_void_p)]


class IntegrationError(RuntimeError):
    """CVode failed (its own message), or a callback into the FMU raised (then that is the cause)."""


class CVodeIntegrator:
    """The states ``x`` of a model with ``derivatives(t, x, dx)`` and ``indicators(t, x, z)``
    (``x`` the states CVode asks about, ``dx`` and ``z`` where the answers go: pointers to
    doubles; ``x`` None for a model without states), integrated from ``start`` to successive targets at
    relative tolerance ``tolerance`` and absolute tolerance ``tolerance * nominal`` per state.
    A model without states integrates one dummy state of derivative 0, so that its event
    indicators are still watched (their roots are found as functions of time)."""

    def __init__(self, states: np.ndarray, nominals: np.ndarray, event_indicators: int, derivatives, indicators,
                 start: float, tolerance: float):
        self._derivatives, self._indicators = derivatives, indicators
        self._dummy = len(states) == 0
        self.size = max(1, len(states))
        self.event_indicators = event_indicators
        self.tolerance = tolerance
        self._failure: BaseException | None = None
        self._message: str | None = None
        self._context = SUNContext()
        self._check("SUNContext_Create", SUNContext_Create(SUN_COMM_NULL, ctypes.byref(self._context)))
        self._x = N_VNew_Serial(self.size, self._context)
        self._absolute = N_VNew_Serial(self.size, self._context)
        self.x = np.ctypeslib.as_array(NV_DATA_S(self._x), (self.size,))
        self._absolute_values = np.ctypeslib.as_array(NV_DATA_S(self._absolute), (self.size,))
        self._memory = CVodeCreate(CV_BDF, self._context)
        # The callbacks are kept as members: CVode holds only their addresses.
        self._rhs = CVRhsFn(self._rhs_callback)
        self._roots = CVRootFn(self._root_callback)
        self._error_handler = SUNErrHandlerFn(self._error_callback)
        self._check("SUNContext_PushErrHandler",
                    SUNContext_PushErrHandler(self._context, self._error_handler, None))
        self._load(states, nominals)
        self._check("CVodeInit", CVodeInit(self._memory, self._rhs, start, self._x))
        self._check("CVodeSVtolerances", CVodeSVtolerances(self._memory, tolerance, self._absolute))
        self._check("CVodeRootInit", CVodeRootInit(self._memory, event_indicators, self._roots))
        self._matrix = SUNDenseMatrix(self.size, self.size, self._context)
        self._solver = SUNLinSol_Dense(self._x, self._matrix, self._context)
        self._check("CVodeSetLinearSolver", CVodeSetLinearSolver(self._memory, self._solver, self._matrix))
        self._check("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(self._memory, MAX_STEPS_PER_TARGET))
        self._check("CVodeSetNoInactiveRootWarn", CVodeSetNoInactiveRootWarn(self._memory))
        self._root_info = (ctypes.c_int * max(1, event_indicators))()
        self._reached = ctypes.c_double()

    def _load(self, states: np.ndarray, nominals: np.ndarray) -> None:
        if self._dummy:
            self.x[:] = 0.0
            self._absolute_values[:] = self.tolerance
        else:
            self.x[:] = states
            self._absolute_values[:] = self.tolerance * np.abs(nominals)

    def restart(self, start: float, states: np.ndarray, nominals: np.ndarray) -> None:
        """Start again at ``start`` from ``states`` (after an event: the history CVode keeps of
        the solution before it is no longer valid)."""
        self._load(states, nominals)
        self._check("CVodeReInit", CVodeReInit(self._memory, start, self._x))
        self._check("CVodeSVtolerances", CVodeSVtolerances(self._memory, self.tolerance, self._absolute))

    def advance(self, target: float) -> tuple[float, list[int]]:
        """Integrate up to ``target`` (never past it); returns the time reached and, if an event
        indicator crossed zero first, the indicators that did (with their direction, +1 or -1,
        as CVode reports it), else []. ``x`` holds the states at the time reached."""
        self._check("CVodeSetStopTime", _set_stop_time(self._memory, target))
        status = CVode(self._memory, target, self._x, ctypes.byref(self._reached), CV_NORMAL)
        if self._failure is not None:
            failure, self._failure = self._failure, None
            raise failure
        if status < 0:
            raise IntegrationError(f"CVode failed at t = {self._reached.value:.9g} s on the way to {target:.9g} s "
                                   f"(status {status}): {self._message or 'no message'}")
        roots = []
        if status == CV_ROOT_RETURN:
            self._check("CVodeGetRootInfo", CVodeGetRootInfo(self._memory, self._root_info))
            roots = [i for i in range(self.event_indicators) if self._root_info[i]]
        return self._reached.value, roots

    def _rhs_callback(self, t, y, ydot, user_data) -> int:
        try:
            if self._dummy:
                NV_DATA_S(ydot)[0] = 0.0
            else:
                self._derivatives(t, NV_DATA_S(y), NV_DATA_S(ydot))
            return 0
        except BaseException as error:  # noqa: BLE001 - raised again by advance(), once CVode returned
            self._failure = error
            return _UNRECOVERABLE

    def _root_callback(self, t, y, gout, user_data) -> int:
        try:
            self._indicators(t, None if self._dummy else NV_DATA_S(y), gout)
            return 0
        except BaseException as error:  # noqa: BLE001 - as in _rhs_callback
            self._failure = error
            return _UNRECOVERABLE

    def _error_callback(self, line, function, file, message, code, user_data, context) -> None:
        self._message = message.decode("utf-8", "replace") if message else None

    def _check(self, function: str, status: int) -> None:
        if status != CV_SUCCESS:
            raise IntegrationError(f"{function} failed (status {status}): {self._message or 'no message'}")

    def close(self) -> None:
        """Free CVode's memory (a second close frees nothing)."""
        if self._memory is None:
            return
        memory = ctypes.c_void_p(self._memory)
        CVodeFree(ctypes.byref(memory))
        _solver_free(self._solver)
        _matrix_destroy(self._matrix)
        N_VDestroy_Serial(self._x)
        N_VDestroy_Serial(self._absolute)
        context = ctypes.c_void_p(self._context.value)
        _context_free(ctypes.byref(context))
        self._memory = None

    def __del__(self):
        if getattr(self, "_memory", None) is not None:
            self.close()
