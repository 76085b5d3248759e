"""Mapping frames from the simulator, with noise-free boxes from the instance masks (test helper)."""

from __future__ import annotations

import numpy as np

from anywherevla.navigation.mapping.semantic_map import SemanticFrame
from anywherevla.perception.detection import Detection


def truth_boxes(sim, min_pixels: int = 30, score: float = 0.9) -> list[Detection]:
    """One detection per object instance visible in the last navigation frame."""
    instances = sim.last_nav_instances
    detections = []
    for k in np.unique(instances):
        if k == 0:
            continue
        ys, xs = np.nonzero(instances == k)
        if len(xs) >= min_pixels:
            box = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
            detections.append(Detection(sim.world.objects[k - 1].cls, score, box))
    return detections


def sim_frame(sim, detections=None) -> SemanticFrame:
    """A frame with the true pose (map frame = world frame)."""
    camera = sim.nav_frame()
    scan = sim.scan()
    dets = truth_boxes(sim) if detections is None else detections
    return SemanticFrame.from_sensors(scan, camera, dets, sim.true_pose())
