"""FMU `LinePlanner`: line segments through waypoints at constant speed (report, 2.5)."""

import math

import numpy as np
from pythonfmu import DefaultExperiment

from phantom_cosim.model import (
    DEFAULT_SPEED,
    DEFAULT_START_TIME,
    DEFAULT_STEP,
    DEFAULT_STOP_TIME,
    DEFAULT_WAYPOINTS,
    WAYPOINT_CAPACITY,
    LinePath,
    check_value,
)
from phantom_cosim.runtime import OUTPUT, PARAMETER, BlockSlave


class LinePlanner(BlockSlave):
    """Desired tip position and velocity at each communication point, stateless in time."""

    description = ("Trajectory generator of the PHANToM task: straight segments through "
                   "n_waypoints waypoints at a constant speed, holding the last waypoint")
    default_experiment = DefaultExperiment(start_time=DEFAULT_START_TIME, stop_time=DEFAULT_STOP_TIME,
                                           step_size=DEFAULT_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n_waypoints = len(DEFAULT_WAYPOINTS)
        self.waypoints = np.zeros((WAYPOINT_CAPACITY, 3))
        self.waypoints[:len(DEFAULT_WAYPOINTS)] = DEFAULT_WAYPOINTS
        self.speed = DEFAULT_SPEED
        self.p_ref = np.array(DEFAULT_WAYPOINTS[0], dtype=float)
        self.v_ref = np.zeros(3)
        self.segment = 1
        self.done = False
        self.add_integer("n_waypoints", PARAMETER, "number of waypoints used from the table",
                         minimum=1, maximum=WAYPOINT_CAPACITY)
        self.add_real_matrix("waypoints", PARAMETER, "waypoint table (x, y, z)", "m",
                             minimum=-1.0, maximum=1.0)
        self.add_real("speed", PARAMETER, "constant tip speed along the path", "m/s", minimum=0.0)
        self.add_real_vector("p_ref", OUTPUT, "desired tip position", "m")
        self.add_real_vector("v_ref", OUTPUT, "desired tip velocity", "m/s")
        self.add_integer("segment", OUTPUT, "1-based index of the active segment")
        self.add_boolean("done", OUTPUT, "true once the last waypoint is reached")
        self.path = None
        self.start_time = 0.0

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = start_time

    def initial_outputs(self):
        check_value(self.instance_name, "n_waypoints", self.n_waypoints, 1, WAYPOINT_CAPACITY)
        check_value(self.instance_name, "speed", self.speed, 0.0, math.inf,
                    lower_inclusive=False, unit="m/s")
        self.path = LinePath(self.waypoints[:self.n_waypoints], self.speed)
        self._sample(self.start_time)

    def do_step(self, current_time, step_size):
        self._sample(current_time + step_size)
        return True

    def _sample(self, time):
        reference = self.path.sample(time - self.start_time)
        self.p_ref[:], self.v_ref[:] = reference.p, reference.v
        self.segment, self.done = reference.segment, reference.done

    def internal_state(self):
        return {"start_time": self.start_time}

    def restore_internal_state(self, state):
        self.start_time = float(state["start_time"])
