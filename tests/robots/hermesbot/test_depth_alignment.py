"""A depth image re-projected into a colour camera beside it, checked against a wall both cameras see."""

import numpy as np

from anywherevla.robots.hermesbot.depth_alignment import DepthToColor


def test_a_wall_seen_by_the_depth_camera_lands_on_the_colour_pixels():
    # D435-like: a wide depth camera, a narrower colour camera 15 mm to its right (optical x).
    k_depth = np.array([[190.0, 0, 160], [0, 190.0, 120], [0, 0, 1]])
    k_color = np.array([[300.0, 0, 160], [0, 300.0, 120], [0, 0, 1]])
    depth_to_color = np.eye(4)
    depth_to_color[0, 3] = -0.015  # a point 15 mm right of the depth camera is straight ahead of the colour one
    # A wall tilted about the vertical axis: z = 2 + 0.5 x in the depth camera's frame.
    h, w = 240, 320
    v, u = np.mgrid[0:h, 0:w] + 0.5
    ray_x = (u - k_depth[0, 2]) / k_depth[0, 0]
    depth = (2.0 / (1.0 - 0.5 * ray_x)).astype(np.float32)
    aligned = DepthToColor(k_depth, k_color, depth_to_color, (h, w)).align(depth)

    # The same wall in the colour camera's frame: z = 2 + 0.5 (x + 0.015).
    cv, cu = np.mgrid[0:h, 0:w] + 0.5
    cray_x = (cu - k_color[0, 2]) / k_color[0, 0]
    expected = (2.0 + 0.5 * 0.015) / (1.0 - 0.5 * cray_x)
    seen = aligned > 0
    assert seen.mean() > 0.97  # the narrower colour view lies inside the depth view
    assert np.abs(aligned[seen] - expected[seen]).max() < 0.02
    # Unaligned, the depth image would be off by centimetres across the picture: the test can tell.
    assert np.abs(depth[seen] - expected[seen]).max() > 0.1
