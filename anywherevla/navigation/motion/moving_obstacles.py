"""People and other moving obstacles from the LiDAR: tracked, and the way they are heading kept clear.

The occupancy grid knows where a person *was*; a person walking at 0.8 m/s toward a base that drives
at 0.3 m/s at most walks into it unless the base steps aside in time. Each new scan:

1. dynamic points: LiDAR returns inside the height band (what the body would hit) that fall on cells
   the grid has mostly held free since it first observed them (``static_fraction``: walls and furniture
   are occupied nearly all the time, floor a person walks over only while it is there), not within
   ``static_margin_cells`` of a mostly-occupied cell (a wall's face cells, hit from one side only and
   grazed by beams, are occupied less than half the time), and off the robot's own body;
2. clusters: those points binned into ``cluster_cell_m`` cells, 8-connected with a one-cell gap
   allowed; a cluster needs ``min_cluster_points`` points, may not be larger than a person and must
   stand ``min_cluster_height_m`` tall (a body is upright; the top of a table is flat: each ring of a
   LiDAR mounted above it draws an arc on it at a fixed range, so the arcs move with the robot, on cells
   the beams had crossed as free above the table from farther away);
3. tracks: each cluster joins the nearest track within ``association_gate_m`` (else starts one); the
   speed is the least-squares slope of the track's positions over ``velocity_window_s``, the direction
   that of the line fitted through its positions over ``direction_window_s`` (a walk is straight; the
   short window's direction is too noisy to extrapolate metres ahead); a track unseen for ``coast_s``
   is dropped;
4. keep-out: for every track moving faster than ``moving_speed_mps``, the capsule swept by its disc
   over ``horizon_s`` (at most ``max_sweep_m`` long), widened by the robot's radius and a margin: the
   cells where the robot's centre must not be when the obstacle passes.

5. trail: the occupancy grid clears a cell slowly (p_miss 0.48), so a person leaves a wake of occupied
   cells metres long that closes doors and corridors for seconds after it has gone; the cells near a
   track's recent positions that are not static structure are given back to the planner.

A walker heading for a wall is taken to turn there and come back along its line (:func:`with_turns`),
once its direction is that of a line fitted through its walk: the short window's direction of a track
just picked up was off by 8-24 degrees for a person walking down a corridor, and such a line meets the
corridor's side wall a few metres on, so that the way back crosses the corridor where the robot stands;
:meth:`KeepOut.time_to_reach` tells when it gets to a point. A walker that stops a metre or so from the
robot is taken to stand for it, its way running through the robot (:meth:`MovingObstacleTracker._waiting`).
The navigator keeps the robot off the cells it would not be through in time, and steps aside when caught
in the way (:mod:`.navigator`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage

from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN, GridSnapshot


@dataclass
class MovingObstacleConfig:
    """Moving-obstacle tracking and keep-out (units in the names)."""

    enabled: bool = True
    # Height band of the returns that count (the robot's body, as the traversability grid's band)
    min_height_m: float = 0.10
    max_height_m: float = 1.30
    # Returns this close to the base's centre are the robot itself
    self_radius_m: float = 0.30
    # A cell is static structure when the grid held it occupied in more than this fraction of the scans
    # since it first observed it; cells observed fewer times than min_observations are not judged
    static_fraction: float = 0.5
    # Points this many cells (or fewer) from a static cell are structure too
    static_margin_cells: int = 2
    min_observations: int = 5
    # Clustering of the dynamic points
    cluster_cell_m: float = 0.10
    min_cluster_points: int = 8
    max_cluster_extent_m: float = 1.2
    # A cluster's returns must span this much height: a body's do (two adjacent rings are 0.2 m apart on it
    # 6 m away, and farther off more rings hit it), a table top's do not
    min_cluster_height_m: float = 0.2
    # Tracking
    association_gate_m: float = 0.6
    coast_s: float = 0.6
    velocity_window_s: float = 1.0
    direction_window_s: float = 3.0
    # The line fit needs the positions spread this far along it
    min_direction_spread_m: float = 0.5
    min_track_span_s: float = 0.3
    moving_speed_mps: float = 0.2
    # Size of a tracked obstacle: the cluster's radius, clamped
    min_radius_m: float = 0.15
    max_radius_m: float = 0.5
    # Keep-out: the obstacle's path over this long, at most this long, widened by the robot radius + margin
    horizon_s: float = 8.0
    max_sweep_m: float = 6.0
    margin_m: float = 0.05
    # A walker that stops (for the robot in its way, or to turn round) keeps its way this long: it is
    # expected to walk on, and a robot standing in front of it must make way
    paused_memory_s: float = 20.0
    # A walker that stands with the robot's centre this close to its own is taken to wait for the robot:
    # its way is taken to run from where it stands through where the robot stood then (for
    # paused_memory_s at most), in place of a paused direction that was not fitted to a line
    give_way_distance_m: float = 1.2
    # Trail: occupied cells within the track's radius plus this of its positions over trail_s are freed
    trail_s: float = 3.0
    trail_margin_m: float = 0.12

    def __post_init__(self) -> None:
        for name in ("cluster_cell_m", "association_gate_m", "velocity_window_s", "horizon_s", "coast_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"MovingObstacleConfig.{name} must be a positive number, got {value!r}")
        if self.max_height_m <= self.min_height_m:
            raise ValueError("MovingObstacleConfig: max_height_m must exceed min_height_m")
        if not self.min_cluster_height_m >= 0:
            raise ValueError(
                f"MovingObstacleConfig.min_cluster_height_m must be metres >= 0, got {self.min_cluster_height_m!r}"
            )
        if not self.paused_memory_s >= 0:
            raise ValueError(f"MovingObstacleConfig.paused_memory_s must be seconds >= 0, got {self.paused_memory_s!r}")
        if not self.give_way_distance_m >= 0:
            raise ValueError(
                "MovingObstacleConfig.give_way_distance_m must be metres >= 0 (0: never), "
                f"got {self.give_way_distance_m!r}"
            )


@dataclass
class Track:
    """One moving obstacle: its recent positions (world x, y) and times, radius and velocity."""

    track_id: int
    times: list[float] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    radii: list[float] = field(default_factory=list)
    radius_m: float = 0.2
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    # the way it last walked (at the fastest it has walked) and when that was (None: never seen walking)
    walk_velocity: np.ndarray | None = None
    walked_s: float = -math.inf
    # whether the direction (of the velocity, of the walk) is that of a line fitted through the walk, not
    # the short window's, which is noisy
    line_fitted: bool = False
    walk_line_fitted: bool = False
    # standing for the robot: the unit direction of its way (toward the robot) and since when (None: not
    # waiting); ``waited`` holds once it has waited while it stands, so that it waits once per stop
    waiting_direction: np.ndarray | None = None
    waiting_since_s: float = -math.inf
    waited: bool = False

    @property
    def position(self) -> np.ndarray:
        return self.positions[-1]

    @property
    def last_seen_s(self) -> float:
        return self.times[-1]

    @property
    def speed_mps(self) -> float:
        return float(np.hypot(*self.velocity))

    def predicted(self, t: float) -> np.ndarray:
        """Where the obstacle is at time ``t`` at its current velocity."""
        return self.position + self.velocity * (t - self.last_seen_s)


@dataclass(frozen=True)
class KeepOut:
    """A capsule: segment ``start`` -> ``end`` (world x, y), half-width ``radius_m`` (robot centre excluded).

    ``position``: where the obstacle is now (default ``start``); it walks toward ``end`` at ``speed_mps``
    (a standing obstacle: ``start == end``, speed 0). ``turn_m``: how far along its line it can walk
    before its body (``body_radius_m``) meets a wall; it is then taken to turn round and walk back along
    the same line (people do not walk through walls; inf: no wall known, :func:`with_turns`)."""

    start: np.ndarray
    end: np.ndarray
    radius_m: float
    speed_mps: float
    position: np.ndarray | None = None
    body_radius_m: float = 0.0
    turn_m: float = math.inf
    line_fitted: bool = True  # the direction is a fitted line's (False: too rough to find a turn by)

    def time_to_reach(self, xy) -> np.ndarray:
        """(...,) seconds until the obstacle's disc (``radius_m``), walking on along its line at its speed,
        first covers each point: 0 where it covers it now, inf where it never will (beside its line, or
        behind it, or past the wall). The line goes on past ``end`` (a refuge must stay clear after the
        horizon too) up to ``turn_m``; the points behind are covered on the way back."""
        enter, _, back = self.passes(xy)
        return np.minimum(enter, back)

    def passes(self, xy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(enter, leave, back): per point, the seconds at which the disc walking on first covers it and
        leaves it again, and at which it covers it again on its way back from the wall (``turn_m``).
        A point the disc will not pass on its way out has enter inf and leave -inf (behind the obstacle,
        or beyond the wall); one it never covers has inf for enter and back. A standing obstacle covers
        its disc now and for ever (enter 0, leave inf)."""
        xy = np.asarray(xy, dtype=np.float64)
        here = self.start if self.position is None else np.asarray(self.position, dtype=np.float64)
        rel = xy - here
        d = self.end - self.start
        n = float(np.hypot(*d))
        never = np.full(rel.shape[:-1], np.inf)
        if n < 1e-9 or self.speed_mps <= 0:
            covered = np.linalg.norm(rel, axis=-1) < self.radius_m
            return np.where(covered, 0.0, np.inf), np.where(covered, np.inf, -np.inf), never
        u = d / n
        along = rel @ u
        across = rel @ np.array([-u[1], u[0]])
        half_chord = np.sqrt(np.maximum(self.radius_m**2 - across**2, 0.0))
        beside = np.abs(across) >= self.radius_m
        ahead = ~beside & (along + half_chord >= 0.0) & (along - half_chord <= self.turn_m)
        enter = np.where(ahead, np.maximum(along - half_chord, 0.0) / self.speed_mps, np.inf)
        leave = np.where(ahead, (along + half_chord) / self.speed_mps, -np.inf)
        back = never
        if math.isfinite(self.turn_m):  # to the wall and back
            back = (self.turn_m + np.maximum(self.turn_m - (along + half_chord), 0.0)) / self.speed_mps
            back = np.where(~beside & (along - half_chord <= self.turn_m), back, np.inf)
        return enter, leave, back

    def distance(self, xy) -> np.ndarray:
        """(..., 2) world points -> (...,) distance to the segment."""
        xy = np.asarray(xy, dtype=np.float64)
        d = self.end - self.start
        length2 = float(d @ d)
        if length2 < 1e-12:
            return np.linalg.norm(xy - self.start, axis=-1)
        t = np.clip(((xy - self.start) @ d) / length2, 0.0, 1.0)
        return np.linalg.norm(xy - (self.start + t[..., None] * d), axis=-1)

    def contains(self, xy, extra_m: float = 0.0) -> np.ndarray:
        return self.distance(xy) < self.radius_m + extra_m

    def across(self, xy) -> np.ndarray:
        """Signed distance of points from the line of travel (positive to its left)."""
        d = self.end - self.start
        n = float(np.hypot(*d))
        if n < 1e-9:
            return np.zeros(np.shape(xy)[:-1])
        return (np.asarray(xy, dtype=np.float64) - self.start) @ (np.array([-d[1], d[0]]) / n)

    def along(self, xy) -> np.ndarray:
        """Coordinate of points along the obstacle's direction of travel (metres from its position)."""
        d = self.end - self.start
        n = float(np.hypot(*d))
        if n < 1e-9:
            return np.zeros(np.shape(xy)[:-1])
        return (np.asarray(xy, dtype=np.float64) - self.start) @ (d / n)


class MovingObstacleTracker:
    """Tracks moving obstacles in the LiDAR scans; see the module docstring."""

    def __init__(self, config: MovingObstacleConfig | None = None, robot_radius_m: float = 0.28):
        self.config = config or MovingObstacleConfig()
        self.robot_radius_m = robot_radius_m
        self.tracks: list[Track] = []
        self._next_id = 0
        self._last_seq: int | None = None
        # per cell of the snapshot lattice: scans observed, scans occupied; the lattice cell of (0, 0);
        self._observed = np.zeros((0, 0), dtype=np.float32)
        self._occupied = np.zeros((0, 0), dtype=np.float32)
        self._origin = np.zeros(2, dtype=np.int64)
        self._resolution: float | None = None

    # ----- update -----------------------------------------------------------------------------------
    def update(self, scan, lidar_to_world: np.ndarray, snapshot: GridSnapshot, now_s: float | None = None) -> bool:
        """Integrate a scan (once per ``scan.seq``); True when it was new."""
        c = self.config
        if not c.enabled:
            return False
        seq = getattr(scan, "seq", None)
        if seq is not None and seq == self._last_seq:
            return False
        self._last_seq = seq
        t = float(scan.stamp_s if now_s is None else now_s)
        self._count(snapshot)
        base_xy = (lidar_to_world @ np.linalg.inv(np.asarray(scan.lidar_to_base, dtype=np.float64)))[:2, 3]
        points = self._dynamic_points(scan, lidar_to_world, base_xy)
        clusters = self._clusters(points, lidar_to_world[:2, 3])
        self._associate(clusters, t)
        self._waiting(base_xy, t)
        return True

    def _count(self, snapshot: GridSnapshot) -> None:
        res = snapshot.resolution_m
        origin = np.rint(np.array(snapshot.origin_xy[::-1]) / res).astype(np.int64)  # lattice (row, col)
        shape = np.array(snapshot.occupancy.shape)
        if self._resolution != res:
            self._observed = np.zeros((0, 0), np.float32)
            self._occupied = np.zeros((0, 0), np.float32)
            self._origin, self._resolution = origin, res
        if self._observed.shape != tuple(shape) or np.any(self._origin != origin):
            self._observed = _realign(self._observed, self._origin, origin, shape)
            self._occupied = _realign(self._occupied, self._origin, origin, shape)
            self._origin = origin
        observed = snapshot.occupancy != UNKNOWN
        self._observed += observed
        occupied = snapshot.occupancy == OCCUPIED
        for tr in self.tracks:  # a tracked obstacle's own cells do not teach the static test
            reach = tr.radius_m + self.config.trail_margin_m
            lo = snapshot.world_to_cell(tr.position - reach)
            hi = snapshot.world_to_cell(tr.position + reach)
            r0, c0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
            r1, c1 = min(int(hi[0]) + 1, occupied.shape[0]), min(int(hi[1]) + 1, occupied.shape[1])
            if r1 <= r0 or c1 <= c0:
                continue
            cells = np.stack(np.mgrid[r0:r1, c0:c1], axis=-1)
            occupied[r0:r1, c0:c1] &= np.linalg.norm(snapshot.cell_to_world(cells) - tr.position, axis=-1) > reach
        self._occupied += occupied

    def _may_move(self, xy: np.ndarray) -> np.ndarray:
        """Points on cells that are not static structure, nor within ``static_margin_cells`` of any."""
        if self._resolution is None or self._observed.size == 0 or len(xy) == 0:
            return np.zeros(len(xy), dtype=bool)
        rc = np.floor(xy[:, ::-1] / self._resolution).astype(np.int64) - self._origin
        h, w = self._observed.shape
        c = self.config
        m = c.static_margin_cells
        out = (rc[:, 0] >= m) & (rc[:, 0] < h - m) & (rc[:, 1] >= m) & (rc[:, 1] < w - m)
        flat = rc[:, 0] * w + rc[:, 1]
        observed, occupied = self._observed.reshape(-1), self._occupied.reshape(-1)
        offsets = [(dr, dc) for dr in range(-m, m + 1) for dc in range(-m, m + 1)]
        window = sorted(offsets, key=lambda d: max(map(abs, d)))
        for dr, dc in window:  # the cell first, then outward: most points stop early
            idx = flat[out] + dr * w + dc
            n_obs = observed[idx]
            out[out] = (n_obs >= c.min_observations) & (occupied[idx] <= c.static_fraction * n_obs)
        return out

    def _dynamic_points(self, scan, lidar_to_world: np.ndarray, base_xy: np.ndarray) -> np.ndarray:
        """(N, 3) world points of the scan that may be on something moving (``base_xy``: the robot's centre)."""
        c = self.config
        points = np.asarray(scan.points_xyz, dtype=np.float64)
        if points.ndim != 2 or points.shape[-1] != 3 or len(points) == 0:
            return np.zeros((0, 3))
        world = points @ lidar_to_world[:3, :3].T + lidar_to_world[:3, 3]
        near = np.hypot(world[:, 0] - base_xy[0], world[:, 1] - base_xy[1]) <= c.self_radius_m
        keep = np.isfinite(world).all(axis=1) & ~near
        keep &= (world[:, 2] >= c.min_height_m) & (world[:, 2] <= c.max_height_m)
        world = world[keep]
        return world[self._may_move(world[:, :2])]

    def _clusters(self, points: np.ndarray, sensor_xy: np.ndarray) -> list[tuple[np.ndarray, float]]:
        """(centre, radius) of each cluster of dynamic points ((N, 3) world).

        The LiDAR sees the near side of a body only: the radius is half the cluster's width across the
        line of sight, and the centre lies behind the visible points' centroid (for a round body, the
        centroid of the visible half is 2 r / pi in front of the centre)."""
        c = self.config
        if len(points) < c.min_cluster_points:
            return []
        xy = points[:, :2]
        cell = np.floor(xy / c.cluster_cell_m).astype(np.int64)
        lo = cell.min(axis=0)
        idx = cell - lo
        shape = idx.max(axis=0) + 1
        grid = np.zeros(tuple(shape), dtype=bool)
        grid[idx[:, 0], idx[:, 1]] = True
        labels, n = ndimage.label(ndimage.binary_dilation(grid, np.ones((3, 3), bool)), np.ones((3, 3), bool))
        point_label = labels[idx[:, 0], idx[:, 1]]
        out = []
        for k in range(1, n + 1):
            member = point_label == k
            pts = xy[member]
            if len(pts) < c.min_cluster_points:
                continue
            if np.any(np.ptp(pts, axis=0) > c.max_cluster_extent_m):
                continue  # larger than a person: not something that walks
            if np.ptp(points[member, 2]) < c.min_cluster_height_m:
                continue  # flat: a table top, not a body
            centroid = pts.mean(axis=0)
            sight = centroid - sensor_xy
            sight = sight / max(float(np.hypot(*sight)), 1e-9)
            across = (pts - centroid) @ np.array([-sight[1], sight[0]])
            radius = float(np.clip(0.5 * np.ptp(across), c.min_radius_m, c.max_radius_m))
            out.append((centroid + sight * radius * 2.0 / math.pi, radius))
        return out

    def _associate(self, clusters: list[tuple[np.ndarray, float]], t: float) -> None:
        c = self.config
        self.tracks = [tr for tr in self.tracks if t - tr.last_seen_s <= c.coast_s]
        free_tracks = list(self.tracks)
        for centroid, radius in sorted(clusters, key=lambda cl: -cl[1]):
            best, best_d = None, c.association_gate_m
            for tr in free_tracks:
                d = float(np.linalg.norm(tr.predicted(t) - centroid))
                if d < best_d:
                    best, best_d = tr, d
            if best is None:
                best = Track(self._next_id)
                self._next_id += 1
                self.tracks.append(best)
            else:
                free_tracks.remove(best)
            best.times.append(t)
            best.positions.append(centroid)
            best.radii.append(radius)
            while best.times[0] < t - max(c.velocity_window_s, c.direction_window_s):
                best.times.pop(0)
                best.positions.pop(0)
                best.radii.pop(0)
            best.radius_m = float(np.median(best.radii))
            best.velocity, best.line_fitted = self._velocity(best)
            if best.speed_mps >= c.moving_speed_mps:  # its way, at the fastest it has walked (it slows to stop)
                before = 0.0 if best.walk_velocity is None else float(np.hypot(*best.walk_velocity))
                fastest = max(best.speed_mps, before)
                best.walk_velocity, best.walked_s = best.velocity * (fastest / best.speed_mps), t
                best.walk_line_fitted = best.line_fitted
                best.waiting_direction, best.waited = None, False

    def _waiting(self, robot_xy: np.ndarray, t: float) -> None:
        """A walker that has just stopped with the robot within ``give_way_distance_m`` is taken to stand for
        it: a person stops for a robot in its way, a metre or less in front of it. The way it will walk on
        runs through where the robot stands. Its walked direction may not say so: a person's track, lost for
        2 s and picked up again as the person stepped on and stopped, had its short window's direction 46
        degrees off the corridor, and the robot took that way as the one to keep out of; person and robot
        each waited for the other until the navigation gave up."""
        c = self.config
        for tr in self.tracks:
            if tr.waited or tr.walk_velocity is None or tr.speed_mps >= c.moving_speed_mps:
                continue
            if t - tr.walked_s > c.paused_memory_s:
                continue  # it has stood a while: not stopped for the robot
            toward = robot_xy - tr.position
            d = float(np.hypot(*toward))
            if 1e-6 < d <= c.give_way_distance_m:
                tr.waiting_direction, tr.waiting_since_s, tr.waited = toward / d, t, True

    def _velocity(self, track: Track) -> tuple[np.ndarray, bool]:
        c = self.config
        all_times = np.array(track.times)
        all_pos = np.array(track.positions)
        recent = all_times >= all_times[-1] - c.velocity_window_s
        times, pos = all_times[recent], all_pos[recent]
        if len(times) < 3 or times[-1] - times[0] < c.min_track_span_s:
            return np.zeros(2), False
        tc = times - times.mean()
        velocity = (tc @ (pos - pos.mean(axis=0))) / float(tc @ tc)
        centred = all_pos - all_pos.mean(axis=0)
        _, sv, vt = np.linalg.svd(centred, full_matrices=False)
        axis = vt[0]
        spread = float(np.ptp(centred @ axis))
        if spread >= c.min_direction_spread_m and sv[0] > 3.0 * (sv[1] if len(sv) > 1 else 0.0):
            return float(velocity @ axis) * axis, True  # along the fitted line of the walk
        return velocity, False

    # ----- output -----------------------------------------------------------------------------------
    def moving_tracks(self) -> list[Track]:
        return [tr for tr in self.tracks if tr.speed_mps >= self.config.moving_speed_mps]

    def keep_outs(self, now_s: float | None = None) -> list[KeepOut]:
        """The capsules the robot's centre must stay out of: a moving track's way ahead; for a walker that
        stopped less than ``paused_memory_s`` ago, the way it walked, from where it stands, and for one
        standing for the robot (:meth:`_waiting`) the way through where the robot stood, in place of the
        walked way when that was not fitted to a line; a standing track's disc (the grid's cells under it
        are given back as its trail, so the disc is what keeps the planner off it)."""
        c = self.config
        out = []
        for tr in self.tracks:
            t = tr.last_seen_s if now_s is None else now_s
            radius = tr.radius_m + self.robot_radius_m + c.margin_m
            ways = []  # (from, velocity, fitted)
            if tr.speed_mps >= c.moving_speed_mps:
                ways.append((tr.predicted(t), tr.velocity, tr.line_fitted))
            else:
                paused = tr.walk_velocity is not None and t - tr.walked_s <= c.paused_memory_s
                waiting = tr.waiting_direction is not None and t - tr.waiting_since_s <= c.paused_memory_s
                if paused and (tr.walk_line_fitted or not waiting):  # paused: walks on later
                    ways.append((tr.position, tr.walk_velocity, tr.walk_line_fitted))
                if waiting:  # standing for the robot: walks on through where it stood
                    speed = float(np.hypot(*tr.walk_velocity))
                    ways.append((tr.position, tr.waiting_direction * speed, False))
            if not ways:  # standing: its disc
                out.append(KeepOut(tr.position, tr.position, radius, 0.0, tr.position, tr.radius_m))
            for here, velocity, fitted in ways:
                speed = float(np.hypot(*velocity))
                end = here + velocity / speed * min(speed * c.horizon_s, c.max_sweep_m)
                out.append(KeepOut(here, end, radius, speed, here, tr.radius_m, line_fitted=fitted))
        return out

    def without_trails(self, snapshot: GridSnapshot) -> GridSnapshot:
        """The snapshot with the occupied cells a tracked obstacle has just walked through set free (the
        obstacle itself is in its keep-out); static structure is never freed."""
        c = self.config
        if not c.enabled or not self.tracks or self._resolution != snapshot.resolution_m:
            return snapshot
        occupancy = snapshot.occupancy
        freed = []
        for track in self.tracks:
            times = np.array(track.times)
            recent = np.array(track.positions)[times >= times[-1] - c.trail_s]
            reach = track.radius_m + c.trail_margin_m
            lo = snapshot.world_to_cell(recent.min(axis=0) - reach)
            hi = snapshot.world_to_cell(recent.max(axis=0) + reach)
            r0, c0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
            r1, c1 = min(int(hi[0]) + 1, occupancy.shape[0]), min(int(hi[1]) + 1, occupancy.shape[1])
            if r1 <= r0 or c1 <= c0:
                continue
            rows, cols = np.nonzero(occupancy[r0:r1, c0:c1] == OCCUPIED)
            if not len(rows):
                continue
            cells = np.stack([rows + r0, cols + c0], axis=1)
            xy = snapshot.cell_to_world(cells)
            d = np.min(np.linalg.norm(xy[:, None, :] - recent[None], axis=2), axis=1)
            near = d <= reach
            cells, xy = cells[near], xy[near]
            freed.append(cells[self._may_move(xy)])
        freed = [f for f in freed if len(f)]
        if not freed:
            return snapshot
        cells = np.concatenate(freed)
        occupancy = occupancy.copy()
        occupancy[cells[:, 0], cells[:, 1]] = FREE
        return replace(snapshot, occupancy=occupancy)

    def reset(self) -> None:
        """Forget the tracks (keeps the memory of free cells)."""
        self.tracks = []
        self._last_seq = None


def _realign(old: np.ndarray, old_origin: np.ndarray, origin: np.ndarray, shape) -> np.ndarray:
    """``old`` (lattice cell ``old_origin`` at its (0, 0)) copied into a zero array of ``shape`` at ``origin``."""
    out = np.zeros(tuple(shape), dtype=old.dtype)
    if old.size:
        lo = np.maximum(old_origin, origin)
        hi = np.minimum(old_origin + np.array(old.shape), origin + np.array(shape))
        if np.all(hi > lo):
            a, b, p, q = lo - origin, hi - origin, lo - old_origin, hi - old_origin
            out[a[0] : b[0], a[1] : b[1]] = old[p[0] : q[0], p[1] : q[1]]
    return out


def cell_centres(costmap, r0: int = 0, r1: int | None = None, c0: int = 0, c1: int | None = None) -> np.ndarray:
    """(rows, cols, 2) world x, y of the centres of the costmap's cells [r0:r1, c0:c1] (all by default)."""
    h, w = costmap.shape
    rows, cols = np.mgrid[r0 : h if r1 is None else r1, c0 : w if c1 is None else c1]
    res = costmap.resolution_m
    return np.stack([costmap.origin_xy[0] + (cols + 0.5) * res, costmap.origin_xy[1] + (rows + 0.5) * res], -1)


def keep_out_deadlines(keep_outs: list[KeepOut], costmap) -> np.ndarray:
    """(H, W) seconds until any obstacle's disc first covers each costmap cell's centre (inf: never)."""
    xy = cell_centres(costmap)
    out = np.full(costmap.shape, np.inf)
    for k in keep_outs:
        np.minimum(out, k.time_to_reach(xy), out=out)
    return out


def with_turns(keep_outs: list[KeepOut], costmap, max_distance_m: float = 30.0) -> list[KeepOut]:
    """The keep-outs with ``turn_m`` set: how far each moving obstacle walks along its line before its body
    (``body_radius_m``) meets the first occupied cell on the line (sampled every cell; occupied cells the
    line starts in are skipped; inf when it meets none within ``max_distance_m`` or leaves the costmap).
    A wall beside the line (a person walking along it) is no turn. Nor is one met by a line not fitted to
    the walk (``line_fitted`` False): inf."""
    res = costmap.resolution_m
    steps = np.arange(0.0, max_distance_m, res)
    out = []
    for k in keep_outs:
        d = k.end - k.start
        n = float(np.hypot(*d))
        if n < 1e-9 or k.speed_mps <= 0 or not k.line_fitted:
            out.append(k)
            continue
        here = k.start if k.position is None else k.position
        rc = costmap.world_to_cell(here + steps[:, None] * (d / n))
        inside = costmap.contains_cell(rc)
        last = int(np.argmin(inside)) if not inside.all() else len(steps)  # the line leaves the costmap
        occupied = costmap.occupied[rc[:last, 0], rc[:last, 1]]
        occupied[: int(np.argmin(occupied)) if not occupied.all() else last] = False
        hit = np.nonzero(occupied)[0]
        turn = max(float(steps[hit[0]]) - k.body_radius_m, 0.0) if len(hit) else math.inf
        out.append(replace(k, turn_m=turn))
    return out


def keep_out_mask(keep_outs: list[KeepOut], costmap, extra_m: float = 0.0) -> np.ndarray | None:
    """(H, W) bool of the costmap's cells whose centres lie inside any keep-out (None when there are none)."""
    if not keep_outs:
        return None
    h, w = costmap.shape
    mask = np.zeros((h, w), dtype=bool)
    for k in keep_outs:
        r = k.radius_m + extra_m
        lo = np.minimum(k.start, k.end) - r
        hi = np.maximum(k.start, k.end) + r
        rc_lo = costmap.world_to_cell(lo)
        rc_hi = costmap.world_to_cell(hi)
        r0, c0 = max(int(rc_lo[0]), 0), max(int(rc_lo[1]), 0)
        r1, c1 = min(int(rc_hi[0]) + 1, h), min(int(rc_hi[1]) + 1, w)
        if r1 <= r0 or c1 <= c0:
            continue
        mask[r0:r1, c0:c1] |= k.contains(cell_centres(costmap, r0, r1, c0, c1), extra_m)
    return mask


__all__ = [
    "KeepOut",
    "MovingObstacleConfig",
    "MovingObstacleTracker",
    "Track",
    "cell_centres",
    "keep_out_deadlines",
    "keep_out_mask",
    "with_turns",
]
