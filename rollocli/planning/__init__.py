"""Planning: the hybrid A* global planner and the motion-primitive local planner (numpy/scipy).

* :func:`plan` searches a 2.5-D ground/flight lattice for the least-energy hybrid path;
  :func:`local_goal` takes the n-th node ahead of the vehicle as the local planner's goal.
* :class:`LocalPlanner` scores degree-9 flat-output primitives against a KD-tree of obstacle points
  and returns a set-point a fixed time ahead along the best one.
"""

from rollocli.planning.costs import EnergyModel, VehicleEnvelope
from rollocli.planning.global_planner import (
    GlobalPlannerOptions,
    HybridPath,
    LocalGoal,
    NoPathError,
    astar,
    local_goal,
    nearest_node_index,
    plan,
    rolling_turn_rad,
)
from rollocli.planning.lattice import Lattice, LatticeOptions, Mobility
from rollocli.planning.polynomial import FlatPolynomials, hermite_weights
from rollocli.planning.primitives import (
    C_COLLISION,
    LocalPlan,
    LocalPlanner,
    LocalPlannerOptions,
    ObstaclePoints,
    Setpoint,
    cloud_to_level,
    cloud_to_world,
)

__all__ = [
    "C_COLLISION",
    "EnergyModel",
    "FlatPolynomials",
    "GlobalPlannerOptions",
    "HybridPath",
    "Lattice",
    "LatticeOptions",
    "LocalGoal",
    "LocalPlan",
    "LocalPlanner",
    "LocalPlannerOptions",
    "Mobility",
    "NoPathError",
    "ObstaclePoints",
    "Setpoint",
    "VehicleEnvelope",
    "astar",
    "cloud_to_level",
    "cloud_to_world",
    "hermite_weights",
    "local_goal",
    "nearest_node_index",
    "plan",
    "rolling_turn_rad",
]
