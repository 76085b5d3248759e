"""Moving-obstacle tracking on hand-made scans: a person walking is tracked and its way kept clear; walls
and furniture seen from a moving robot are not."""

import math
from dataclasses import replace

import numpy as np
import pytest

from anywherevla.navigation.footprint import FootprintConfig
from anywherevla.navigation.mapping.grids import OCCUPIED
from anywherevla.navigation.motion.costmap import Costmap
from anywherevla.navigation.motion.moving_obstacles import (
    KeepOut,
    MovingObstacleConfig,
    MovingObstacleTracker,
    keep_out_mask,
    with_turns,
)
from anywherevla.robots.interface import LidarScan
from tests.navigation.motion import RES, snapshot, walled_room

ROOM = (8.0, 4.0)  # metres; one-cell walls at the border


def _room_snapshot(stool_xy=None):
    occupancy = walled_room(*ROOM)
    if stool_xy is not None:  # a stool the grid already holds occupied
        rc = (int(stool_xy[1] / RES), int(stool_xy[0] / RES))
        occupancy[rc[0] - 2 : rc[0] + 3, rc[1] - 2 : rc[1] + 3] = OCCUPIED
    return snapshot(occupancy)


def _wall_points(sensor_xy, height=0.5):
    """Where beams at every 0.5 deg from the sensor hit the room's inner wall faces (no occlusion)."""
    w, h = ROOM[0] - RES, ROOM[1] - RES
    out = []
    for a in np.radians(np.arange(0.0, 360.0, 0.5)):
        d = np.array([math.cos(a), math.sin(a)])
        ts = []
        for axis, lo, hi in ((0, RES, w), (1, RES, h)):
            if abs(d[axis]) > 1e-9:
                ts += [(lo - sensor_xy[axis]) / d[axis], (hi - sensor_xy[axis]) / d[axis]]
        t = min(t for t in ts if t > 0)
        out.append([*(np.asarray(sensor_xy) + t * d), height])
    return np.array(out)


def _body_points(center_xy, radius, sensor_xy, heights=(0.3, 0.6, 0.9)):
    """The near half of a round body (a person's legs and trunk) as the LiDAR sees it."""
    center = np.asarray(center_xy, dtype=float)
    toward = np.asarray(sensor_xy, dtype=float) - center
    base = math.atan2(toward[1], toward[0])
    angles = base + np.radians(np.linspace(-85, 85, 25))
    ring = center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.array([[x, y, z] for z in heights for x, y in ring])


def _scan(world_points, sensor_xy, seq):
    """A scan in the LiDAR frame of a LiDAR at sensor_xy (height 0, no rotation), mounted at the base centre."""
    pts = np.asarray(world_points, dtype=np.float32).copy()
    pts[:, :2] -= np.asarray(sensor_xy, dtype=np.float32)
    n = len(pts)
    return LidarScan(pts, np.zeros(n, np.uint8), np.zeros(n, np.float32), seq * 0.1, np.eye(4), seq)


def _pose_matrix(xy):
    m = np.eye(4)
    m[:2, 3] = xy
    return m


def test_a_person_walking_is_tracked_and_the_way_ahead_kept_out():
    tracker = MovingObstacleTracker(MovingObstacleConfig(), FootprintConfig())
    grid = _room_snapshot()
    robot = np.array([6.5, 2.0])
    for seq in range(25):  # 2.5 s at 10 Hz, walking toward the robot at 0.8 m/s
        person = np.array([1.0 + 0.08 * seq, 2.0])
        points = np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)])
        assert tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)
        if seq == 8:  # tracked 0.4 s (0.32 m): moving, in the short window's direction, no line fitted yet
            assert [(k.speed_mps > 0, k.line_fitted) for k in tracker.keep_outs()] == [(True, False)]
    assert not tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)  # same scan twice
    moving = tracker.moving_tracks()
    assert len(moving) == 1, tracker.tracks
    track = moving[0]
    assert np.allclose(track.velocity, [0.8, 0.0], atol=0.08)
    assert track.radius_m == pytest.approx(0.2, abs=0.06)
    assert np.linalg.norm(track.position - person) < 0.1  # the centre, not the near side's centroid
    (keep_out,) = tracker.keep_outs()
    assert keep_out.contains(robot)  # the robot stands in its way
    assert keep_out.radius_m == pytest.approx(
        track.radius_m + FootprintConfig().radius_m + MovingObstacleConfig().margin_m
    )
    assert not keep_out.contains(robot + [0.0, 0.7])  # a step aside is clear
    assert not keep_out.contains(person - [0.8, 0.0])  # behind the person is clear
    assert keep_out.along(robot) > 0 and abs(keep_out.across(robot)) < 0.1
    assert keep_out.line_fitted  # 2 m walked along a line


def test_a_walker_that_stops_in_front_of_the_robot_keeps_its_way_for_a_while():
    """A person who stopped for the robot will walk on once it may: the robot is still in its way (and must
    make way, not wait for the person); after paused_memory_s a standing person is just a disc."""
    config = MovingObstacleConfig()
    tracker = MovingObstacleTracker(config, FootprintConfig())
    grid = _room_snapshot()
    robot = np.array([4.0, 2.0])
    seq = 0
    for seq in range(25):  # 2.5 s at 10 Hz toward the robot at 0.8 m/s, then stands 0.6 m short of it
        person = np.array([1.4 + 0.08 * min(seq, 15), 2.0])
        tracker.update(
            _scan(np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)]), robot, seq),
            _pose_matrix(robot),
            grid,
        )
    assert tracker.moving_tracks() == []  # it stands
    (paused,) = tracker.keep_outs()
    assert paused.speed_mps == pytest.approx(0.8, abs=0.1) and paused.contains(robot + [0.4, 0.0])
    assert np.linalg.norm(paused.start - person) < 0.1 and not paused.contains(person - [0.8, 0.0])
    points = np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)])
    stop_s = 1.5  # when it stopped
    for seq in range(25, 25 + int(round((config.paused_memory_s + 1.0) * 10))):  # it goes on standing
        tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)
        if seq * 0.1 - stop_s < config.paused_memory_s - 1.0:
            assert tracker.keep_outs()[0].contains(robot + [0.4, 0.0]), seq
    (standing,) = tracker.keep_outs()
    assert standing.speed_mps == 0.0 and not standing.contains(robot + [0.4, 0.0])
    with pytest.raises(ValueError, match="paused_memory_s"):
        MovingObstacleConfig(paused_memory_s=-1.0)


def test_a_person_standing_where_the_grid_marks_it_occupied_stays_a_track():
    """The grid marks a standing person's cells occupied scan after scan; were those scans to count toward
    the static-structure test, the person's own returns would soon be judged structure and its track lost,
    leaving the robot with no keep-out for it. The cells under a track do not count."""
    tracker = MovingObstacleTracker(MovingObstacleConfig(), FootprintConfig())
    robot = np.array([4.0, 2.0])
    for seq in range(80):  # 1.5 s toward the robot at 0.8 m/s, then 6.5 s standing 1 m short of it
        person = np.array([1.8 + 0.08 * min(seq, 15), 2.0])
        occupancy = walled_room(*ROOM)
        rows, cols = np.mgrid[0 : occupancy.shape[0], 0 : occupancy.shape[1]]
        under = np.hypot((cols + 0.5) * RES - person[0], (rows + 0.5) * RES - person[1]) <= 0.2
        occupancy[under] = OCCUPIED  # what the mapper holds where the person stands
        points = np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)])
        tracker.update(_scan(points, robot, seq), _pose_matrix(robot), snapshot(occupancy))
    assert len(tracker.tracks) == 1, tracker.tracks
    assert np.linalg.norm(tracker.tracks[0].position - person) < 0.1
    ways = tracker.keep_outs()  # and it keeps the way it walked (it stopped 6.5 s ago), through the robot
    assert ways and all(k.speed_mps > 0.5 and k.contains(robot) for k in ways), ways


def test_a_walker_that_stops_close_to_the_robot_is_taken_to_wait_for_it():
    """A person stops for a robot in its way. Picked up again just before it stopped, its track has walked
    too little for a line fit, and the short window's direction is 60 degrees off the robot: that way
    leaves the robot outside it, and each waits for the other. Within give_way_distance_m the way is
    taken to run through the robot instead; for paused_memory_s, then the person is a disc."""

    def stop_close(config):
        tracker = MovingObstacleTracker(config, FootprintConfig())
        grid = _room_snapshot()
        robot = np.array([4.0, 2.0])
        heading = np.array([math.cos(math.radians(60)), math.sin(math.radians(60))])
        start = np.array([3.19, 2.0]) - 0.48 * heading
        for seq in range(26):  # 0.6 s at 0.8 m/s (0.48 m, no line), then stands 0.81 m from the robot
            person = start + 0.08 * min(seq, 6) * heading
            points = np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)])
            tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)
        assert tracker.moving_tracks() == []
        return tracker, robot, points, grid, seq

    tracker, robot, _, _, _ = stop_close(MovingObstacleConfig(give_way_distance_m=0.0))
    (walked,) = tracker.keep_outs()
    assert not walked.line_fitted and not walked.contains(robot)  # the window's way misses the robot

    config = MovingObstacleConfig()
    tracker, robot, points, grid, seq = stop_close(config)
    (waiting,) = tracker.keep_outs()
    assert waiting.contains(robot) and waiting.along(robot) > 0 and abs(waiting.across(robot)) < 0.05
    assert waiting.speed_mps == pytest.approx(walked.speed_mps) and not waiting.line_fitted  # at its walk's speed
    assert not waiting.contains(robot + [0.0, 0.75])  # stepping aside across it makes way
    stood = seq
    for seq in range(stood + 1, stood + 1 + int(round(config.paused_memory_s * 10))):  # it goes on standing
        tracker.update(_scan(points, robot + [0.0, 0.75], seq), _pose_matrix(robot + [0.0, 0.75]), grid)
        if seq * 0.1 < config.paused_memory_s:  # it stood for the robot after walking 0.6 s
            assert tracker.keep_outs()[0].contains(robot), seq  # where the robot stood: not where it is
    (standing,) = tracker.keep_outs()
    assert standing.speed_mps == 0.0 and not standing.contains(robot)  # once per stop, not again
    with pytest.raises(ValueError, match="give_way_distance_m"):
        MovingObstacleConfig(give_way_distance_m=-0.5)


def test_walls_and_a_stool_seen_from_a_driving_robot_are_not_moving():
    grid = _room_snapshot(stool_xy=(4.0, 1.0))
    tracker = MovingObstacleTracker()
    free_stool = np.array([5.0, 3.0])  # an obstacle on cells the grid had free (a chair pushed in)
    for seq in range(40):  # the robot drives past at 0.3 m/s
        robot = np.array([1.0 + 0.03 * seq, 2.0])
        points = np.concatenate(
            [
                _wall_points(robot),
                _body_points((4.0, 1.0), 0.2, robot),
                _body_points(free_stool, 0.2, robot),
            ]
        )
        tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)
    assert tracker.moving_tracks() == []
    # the stool on free cells is tracked (it could start moving), the one on occupied cells and the walls are not
    assert len(tracker.tracks) == 1 and np.linalg.norm(tracker.tracks[0].position - free_stool) < 0.15
    # standing: its disc is kept out (its cells in the grid are given back as a trail), nothing ahead of it
    (keep_out,) = tracker.keep_outs()
    assert keep_out.speed_mps == 0.0 and keep_out.contains(free_stool + [0.4, 0.0])
    assert not keep_out.contains(free_stool + [1.0, 0.0])
    assert keep_out.time_to_reach(free_stool + [0.4, 0.0]) == 0.0
    assert np.isinf(keep_out.time_to_reach(free_stool + [1.0, 0.0]))


def _table_top_points(sensor_xy, lo, hi, top_m=0.75, lidar_m=1.08):
    """Where the rings below the horizon of a LiDAR ``lidar_m`` high hit a table top ``top_m`` high over the
    rectangle lo..hi: each ring an arc at the range where it comes down to the top's height."""
    reach = (lidar_m - top_m) / np.tan(-np.radians(np.arange(-15.0, 0.0, 2.0)))  # (rings,)
    azimuth = np.radians(np.arange(0.0, 360.0, 0.2))
    xy = np.asarray(sensor_xy) + reach[:, None, None] * np.stack([np.cos(azimuth), np.sin(azimuth)], -1)
    xy = xy.reshape(-1, 2)
    xy = xy[np.all((xy >= lo) & (xy <= hi), axis=1)]
    return np.column_stack([xy, np.full(len(xy), top_m)])


def test_a_table_top_seen_from_a_lidar_above_it_is_not_a_walker():
    """A LiDAR mounted above a table top draws an arc on it with each ring; as the robot drives up, the arcs
    slide over cells the beams had crossed as free (above the table, from farther away) at the robot's
    speed: flat, they are not taken for a body that moves."""
    tracker = MovingObstacleTracker()
    lo, hi = np.array([3.0, 1.6]), np.array([4.2, 2.4])
    seen = 0
    for seq in range(40):  # the robot drives toward the table at 0.3 m/s
        robot = np.array([0.6 + 0.03 * seq, 2.0])
        top = _table_top_points(robot, lo, hi)
        seen += len(top)
        points = np.concatenate([_wall_points(robot), top])
        tracker.update(_scan(points, robot, seq), _pose_matrix(robot), _room_snapshot())
    assert seen > 40 * 8  # the table top was hit in the scans
    assert tracker.moving_tracks() == [] and tracker.keep_outs() == []
    with pytest.raises(ValueError, match="min_cluster_height_m"):
        MovingObstacleConfig(min_cluster_height_m=-0.1)


def test_time_until_a_walking_obstacle_reaches_a_point():
    # at (2, 2) walking +x at 0.8 m/s; keep-out radius 0.5
    keep_out = KeepOut(np.array([2.0, 2.0]), np.array([8.0, 2.0]), 0.5, 0.8, np.array([2.0, 2.0]))
    points = np.array([[6.0, 2.0], [6.0, 2.3], [20.0, 2.0], [2.2, 2.0], [1.0, 2.0], [6.0, 2.6], [1.7, 2.0]])
    t = keep_out.time_to_reach(points)
    assert t[0] == pytest.approx((4.0 - 0.5) / 0.8)  # straight ahead: when its disc's front gets there
    assert t[1] == pytest.approx((4.0 - 0.4) / 0.8)  # 0.3 m aside: the disc's chord is shorter
    assert t[2] == pytest.approx((18.0 - 0.5) / 0.8)  # its line goes on past the sweep
    assert t[3] == 0.0  # inside it now
    assert np.isinf(t[4]) and np.isinf(t[5])  # behind it, beside its line
    assert t[6] == 0.0  # just behind its centre, still under its disc


def test_a_walker_heading_for_a_wall_is_expected_back_along_its_line():
    """People do not walk through walls: the turn is where the body meets the first wall on the line, and
    the cells behind the walker are covered on its way back; a wall beside the line is no turn."""
    costmap = Costmap(walled_room(*ROOM), (0.0, 0.0), RES)  # walls along x = 0 and x = 8 (one cell)
    east = KeepOut(np.array([2.0, 2.0]), np.array([5.0, 2.0]), 0.5, 0.8, np.array([2.0, 2.0]), body_radius_m=0.2)
    along_wall = replace(east, start=np.array([2.0, 0.3]), end=np.array([5.0, 0.3]), position=np.array([2.0, 0.3]))
    (turning, beside, standing) = with_turns([east, along_wall, replace(east, speed_mps=0.0)], costmap)
    wall_x = 8.0 - RES  # the east wall's cell starts here; the line meets its first sample inside it
    assert turning.turn_m == pytest.approx(wall_x - 2.0 - 0.2, abs=RES)
    assert beside.turn_m == pytest.approx(turning.turn_m)  # the wall 0.3 m beside it does not turn it
    assert math.isinf(standing.turn_m)
    # a direction not fitted to a line through the walk (a track just picked up) finds no turn
    (rough,) = with_turns([replace(east, line_fitted=False)], costmap)
    assert math.isinf(rough.turn_m)
    t = turning.time_to_reach(np.array([[4.0, 2.0], [1.0, 2.0], [9.0, 2.0]]))
    assert t[0] == pytest.approx((2.0 - 0.5) / 0.8)  # ahead: as without a wall
    back_from = turning.turn_m
    assert t[1] == pytest.approx((back_from + back_from - (-1.0 + 0.5)) / 0.8)  # behind: to the wall and back
    assert math.isinf(t[2])  # past the wall
    assert math.isinf(east.time_to_reach(np.array([1.0, 2.0])))  # no wall known: never behind


def test_disabled_tracker_does_nothing():
    tracker = MovingObstacleTracker(MovingObstacleConfig(enabled=False))
    robot = np.array([6.5, 2.0])
    scan = _scan(_body_points((3.0, 2.0), 0.2, robot), robot, 1)
    assert not tracker.update(scan, _pose_matrix(robot), _room_snapshot())
    assert tracker.tracks == [] and tracker.keep_outs() == []


def test_keep_out_mask_and_costmap_with_keep_out():
    costmap = Costmap(walled_room(*ROOM), (0.0, 0.0), RES)
    keep_out = KeepOut(np.array([2.0, 2.0]), np.array([5.0, 2.0]), 0.5, 0.8)
    mask = keep_out_mask([keep_out], costmap)
    centres = costmap.cell_to_world(np.argwhere(mask))
    assert np.all(keep_out.distance(centres) < 0.5)
    outside = costmap.cell_to_world(np.argwhere(~mask))
    assert np.all(keep_out.distance(outside) >= 0.5 - 1e-9)
    assert keep_out_mask([], costmap) is None
    with_keep_out = costmap.with_keep_out(mask)
    assert with_keep_out.is_lethal([3.5, 2.0]) and not costmap.is_lethal([3.5, 2.0])
    assert with_keep_out.cost_at([3.5, 2.0]) == 1.0
    assert not with_keep_out.is_lethal([3.5, 2.7])
    assert np.array_equal(with_keep_out.keep_out, mask & ~costmap.lethal)
    assert not costmap.keep_out.any()  # the original is unchanged
    assert np.array_equal(with_keep_out.obstacle_distance_m, costmap.obstacle_distance_m)
    with pytest.raises(ValueError, match="mask shape"):
        costmap.with_keep_out(np.ones((3, 3), bool))


def test_the_wake_a_person_leaves_in_the_grid_is_given_back_but_walls_are_not():
    tracker = MovingObstacleTracker()
    grid = _room_snapshot()
    robot = np.array([6.5, 2.0])
    for seq in range(25):
        person = np.array([1.0 + 0.08 * seq, 2.0])
        points = np.concatenate([_wall_points(robot), _body_points(person, 0.2, robot)])
        tracker.update(_scan(points, robot, seq), _pose_matrix(robot), grid)
    occupancy = grid.occupancy.copy()
    wake = (slice(int(1.9 / RES), int(2.1 / RES) + 1), slice(int(2.0 / RES), int(2.8 / RES)))
    occupancy[wake] = OCCUPIED  # the cells the person walked through, still held occupied
    with_wake = snapshot(occupancy)
    cleared = tracker.without_trails(with_wake)
    assert not np.any(cleared.occupancy[wake] == OCCUPIED)
    assert np.array_equal(cleared.occupancy[0, :], grid.occupancy[0, :])  # the wall stays
    assert np.sum(cleared.occupancy == OCCUPIED) == np.sum(grid.occupancy == OCCUPIED)
    assert np.sum(with_wake.occupancy == OCCUPIED) > np.sum(grid.occupancy == OCCUPIED)  # input unchanged
