"""LeRobot robot ``hermesbot_sim``: the simulated HermesBot behind the same interface as the real one.

Beside LeRobot's ``Robot`` methods it offers ``read_scan()``, ``read_scans()``, ``wait_for_scan()``,
``read_nav_camera()``, ``read_pose()``, ``send_base_velocity()``, ``stop_base()`` and ``clock`` (simulated
time). Reads follow the sensor contract of :mod:`anywherevla.robots.interface`, as on the real robot: the
newest sample with its capture time, never a wait; the LiDAR sweeps its rotation over 0.1 s of physics. Each
``send_action`` is one
control period: it applies the action and advances the simulation by ``1 / config.fps`` seconds, so
LeRobot's record and rollout loops produce data at the configured rate whatever the wall time.
``clock.sleep(dt)`` advances the simulation by ``dt``.
"""

from __future__ import annotations

import logging
import math
import weakref
from collections.abc import Iterable
from functools import cached_property

from lerobot.lerobot_types import RobotAction, RobotObservation
from lerobot.robots import Robot
from lerobot.robots.utils import ensure_safe_goal_position
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected
from lerobot.utils.errors import DeviceNotConnectedError

from anywherevla.robots.hermesbot_description import MOTORS
from anywherevla.robots.interface import CameraFrame, LidarScan, Pose2D, selected_cameras
from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig

logger = logging.getLogger(__name__)

# The connected simulated robots of this process: the privileged expert finds its robot here.
_CONNECTED: weakref.WeakSet[HermesBotSim] = weakref.WeakSet()


def connected_robot() -> HermesBotSim:
    """The one connected ``hermesbot_sim`` robot of this process."""
    robots = list(_CONNECTED)
    if len(robots) != 1:
        raise RuntimeError(
            f"expected exactly one connected hermesbot_sim robot in this process, found {len(robots)}; "
            "the simulator expert drives the simulated robot that the same command connects"
        )
    return robots[0]


class SimClock:
    """Simulated time: ``sleep`` runs the physics for that long."""

    def __init__(self, simulation):
        self._sim = simulation

    def now(self) -> float:
        return self._sim.time_s

    def sleep(self, duration_s: float) -> None:
        if duration_s > 0:
            self._sim.step(duration_s)


class SimulatedCamera:
    """One of the VLA cameras, rendered by MuJoCo on request (LeRobot robots expose a `cameras` dict)."""

    def __init__(self, robot: HermesBotSim, name: str, fps: int, width: int, height: int):
        self._robot = robot
        self.name = name
        self.width, self.height, self.fps = width, height, fps

    def read(self):
        return self._robot.simulation.render(self.name, (self.width, self.height))


class HermesBotSim(Robot):
    config_class = HermesBotSimConfig
    name = "hermesbot_sim"

    def __init__(self, config: HermesBotSimConfig):
        super().__init__(config)
        self.config = config
        self.simulation = None
        self.clock: SimClock | None = None
        self.episode = 0
        self.pickplace = None  # the current PickPlaceScene when config.scene == "pickplace"
        self.cameras = {
            name: SimulatedCamera(self, name, config.fps, config.camera_width, config.camera_height)
            for name in config.camera_names
        }

    # ----- features -------------------------------------------------------------------------------
    @property
    def _state_ft(self) -> dict[str, type]:
        ft = {f"{m}.pos": float for m in MOTORS}
        if self.config.use_base:
            ft.update({"x.vel": float, "theta.vel": float})
        return ft

    @property
    def _cameras_ft(self) -> dict[str, tuple]:
        c = self.config
        return {name: (c.camera_height, c.camera_width, 3) for name in c.camera_names}

    @cached_property
    def observation_features(self) -> dict[str, type | tuple]:
        return {**self._state_ft, **self._cameras_ft}

    @cached_property
    def action_features(self) -> dict[str, type]:
        return self._state_ft

    # ----- connection -----------------------------------------------------------------------------
    @property
    def is_connected(self) -> bool:
        return self.simulation is not None

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        self.episode = 0
        self._build()
        _CONNECTED.add(self)
        logger.info("%s connected to world '%s' (seed %s)", self, self.simulation.world.name, self.config.seed)

    def new_episode(self) -> None:
        """Start the next scene: with ``scene="pickplace"``, a new seeded placement of the object and the
        robot at its approach pose; with ``scene="world"``, the world again from its start."""
        if self.simulation is None:
            raise DeviceNotConnectedError(f"{self} is not connected.")
        self.simulation.close()
        self.episode += 1
        self._build()

    def _build(self) -> None:
        from anywherevla.sim.pickplace import make_pickplace_scene
        from anywherevla.sim.simulator import HermesBotSimulation
        from anywherevla.sim.world import load_world

        c = self.config
        seed = (c.seed or 0) + self.episode
        if c.scene == "pickplace":
            self.pickplace = make_pickplace_scene(load_world(c.world), seed, c.target_class)
            world = self.pickplace.world
        else:
            self.pickplace = None
            world_seed = None if c.seed is None else seed
            reachable = (c.target_class,) if c.placement == "reachable" else ()
            world = load_world(c.world, seed=world_seed, radius_m=c.spawn_radius_m, reachable_classes=reachable)
        self.simulation = HermesBotSimulation(world, c.simulation, seed=seed)
        self.clock = SimClock(self.simulation)

    @property
    def is_calibrated(self) -> bool:
        return True

    def calibrate(self) -> None:
        """The simulated servos report calibrated positions; nothing to do."""

    def configure(self) -> None:
        """Nothing to configure in simulation."""

    # ----- LeRobot I/O ----------------------------------------------------------------------------
    @check_if_not_connected
    def get_observation(self, cameras: Iterable[str] | None = None) -> RobotObservation:
        """Joints, base velocities and the VLA cameras' images; ``cameras`` names those rendered (None: all)."""
        sim = self.simulation
        obs: RobotObservation = {f"{m}.pos": v for m, v in sim.arm_positions_deg().items()}
        if self.config.use_base:
            v, w = sim.measured_base_velocity
            obs["x.vel"] = float(v)
            obs["theta.vel"] = math.degrees(w)
        for name in selected_cameras(self.cameras, cameras):
            obs[name] = self.cameras[name].read()
        return obs

    @check_if_not_connected
    def send_action(self, action: RobotAction) -> RobotAction:
        """Apply joint targets (and base velocities), then run one control period of physics."""
        sim = self.simulation
        unknown = set(action) - set(self.action_features)
        if unknown:
            raise ValueError(f"unknown action keys {sorted(unknown)}; this robot takes {list(self.action_features)}")
        goal = {k.removesuffix(".pos"): float(v) for k, v in action.items() if k.endswith(".pos")}
        if self.config.max_relative_target is not None:
            present = sim.arm_positions_deg()
            goal_present = {m: (g, present[m]) for m, g in goal.items()}
            goal = ensure_safe_goal_position(goal_present, self.config.max_relative_target)
        sent: RobotAction = {f"{m}.pos": v for m, v in sim.set_arm_targets(goal).items()}
        if self.config.use_base and ("x.vel" in action or "theta.vel" in action):
            v = float(action.get("x.vel", 0.0))
            w = math.radians(float(action.get("theta.vel", 0.0)))
            sim.set_base_velocity(v, w)
            sent["x.vel"], sent["theta.vel"] = v, math.degrees(w)
        sim.step(1.0 / self.config.fps)
        return sent

    @check_if_not_connected
    def disconnect(self) -> None:
        _CONNECTED.discard(self)
        self.simulation.stop_base()
        self.simulation.close()
        self.simulation = None
        self.clock = None
        logger.info("%s disconnected", self)

    # ----- mobile-manipulator interface -------------------------------------------------------------
    @check_if_not_connected
    def read_scan(self) -> LidarScan:
        """The newest full rotation, without waiting for a fresh one."""
        return self.simulation.scan()

    @check_if_not_connected
    def read_scans(self, after_seq: int) -> list[LidarScan]:
        """Every rotation held that is newer than ``after_seq``, oldest first, without waiting."""
        return self.simulation.scans_after(after_seq)

    @check_if_not_connected
    def wait_for_scan(self, after_seq: int, timeout_s: float = 0.5) -> LidarScan:
        """The newest rotation once one newer than ``after_seq`` exists: the world runs on (the physics
        steps) while the robot waits, at most ``timeout_s``; TimeoutError when none comes."""
        sim = self.simulation
        deadline = sim.time_s + timeout_s
        while True:
            scans = sim.scans_after(after_seq)
            if scans:
                return scans[-1]
            if sim.time_s >= deadline - 1e-9:
                raise TimeoutError(f"no full simulated VLP-16 rotation within {timeout_s:.2f} s of simulated time")
            sim.step(min(sim.params.lidar.slice_period_s, deadline - sim.time_s))

    @check_if_not_connected
    def read_nav_camera(self) -> CameraFrame:
        return self.simulation.nav_frame()

    @check_if_not_connected
    def read_pose(self) -> Pose2D:
        """Wheel odometry; its frame's origin is where the robot stood when it connected."""
        return self.simulation.odometry_pose()

    @check_if_not_connected
    def send_base_velocity(self, v_mps: float, w_radps: float) -> None:
        self.simulation.set_base_velocity(v_mps, w_radps)

    @check_if_not_connected
    def stop_base(self) -> None:
        self.simulation.stop_base()
