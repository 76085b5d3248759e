"""Motion: costmap, global planner, path follower and the navigator that ties them to the robot.

What Nav2 (NavFn + a local controller) did for the paper's authors: the occupancy grid inflated by the
robot's radius (:mod:`.costmap`), the cheapest 8-connected path on it (:mod:`.planner`), regulated pure
pursuit for the differential drive (:mod:`.follower`), and ``Navigator.navigate_to`` (:mod:`.navigator`)
with periodic replanning and recovery on the robot's clock; people and other moving obstacles are
tracked in the LiDAR scans and the way they are heading kept clear (:mod:`.moving_obstacles`).
"""

from anywherevla.navigation.motion.costmap import Costmap, CostmapConfig
from anywherevla.navigation.motion.follower import FollowerConfig, FollowStatus, RegulatedPurePursuit
from anywherevla.navigation.motion.moving_obstacles import KeepOut, MovingObstacleConfig, MovingObstacleTracker
from anywherevla.navigation.motion.navigator import (
    RECOVERIES,
    NavigationResult,
    Navigator,
    NavigatorConfig,
    register_recovery,
)
from anywherevla.navigation.motion.planner import DistanceField, GlobalPlanner, Plan, PlannerConfig

__all__ = [
    "RECOVERIES",
    "Costmap",
    "CostmapConfig",
    "DistanceField",
    "FollowStatus",
    "FollowerConfig",
    "GlobalPlanner",
    "KeepOut",
    "MovingObstacleConfig",
    "MovingObstacleTracker",
    "NavigationResult",
    "Navigator",
    "NavigatorConfig",
    "Plan",
    "PlannerConfig",
    "RegulatedPurePursuit",
    "register_recovery",
]
