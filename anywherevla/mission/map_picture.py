"""map.png: what the robot knew at the end of a mission, at a glance.

The explored grid (free, obstacle, unknown) with what the navigation camera has seen tinted, the path
driven, the goals it drove to (frontiers and the approach pose), the mapped objects with their
confidence, the target, and where the command was given. Everything comes from the robot's own map.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN


def draw_mission_map(mission, path: Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    snapshot = mission.mapper.snapshot()
    occ = snapshot.occupancy
    image = np.full((*occ.shape, 3), 0.55)  # unknown: grey
    image[occ == FREE] = (0.97, 0.97, 0.97)
    image[(occ == FREE) & snapshot.camera_seen] = (0.80, 0.90, 1.0)  # seen by the navigation camera
    image[occ == OCCUPIED] = (0.15, 0.15, 0.15)
    h, w = occ.shape
    x0, y0 = snapshot.origin_xy
    extent = (x0, x0 + w * snapshot.resolution_m, y0, y0 + h * snapshot.resolution_m)

    fig, ax = plt.subplots(figsize=(10, 8), dpi=110)
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    if mission.trajectory:
        t = np.asarray(mission.trajectory)
        ax.plot(t[:, 1], t[:, 2], "-", color="tab:red", lw=1.4, label="path driven")
    report = mission.report
    if report is not None:
        s = report.start_pose
        ax.plot(s.x, s.y, "*", color="gold", ms=16, mec="k", label="command given here")
    goals = getattr(mission.navigator, "goals", [])
    if goals:
        g = np.asarray(goals)
        reached = g[:, 2] > 0.5
        ax.plot(g[reached, 0], g[reached, 1], "o", color="tab:green", ms=6, label="goals reached")
        ax.plot(g[~reached, 0], g[~reached, 1], "x", color="tab:orange", ms=7, mew=2, label="goals not reached")
    for obj in mission.mapper.semantic_map.objects():
        x, y = obj.centroid[:2]
        ax.plot(x, y, "s", color="tab:purple", ms=5)
        ax.annotate(
            f"{obj.class_name} {obj.confidence:.2f}", (x, y), xytext=(4, 4), textcoords="offset points", fontsize=7
        )
    if report is not None and report.target is not None:
        x, y = report.target.centroid[:2]
        ax.plot(x, y, "o", ms=18, mfc="none", mec="tab:red", mew=2.5, label=f"target: {report.target.class_name}")
    pose = mission.approach_pose
    if pose is not None:
        ax.arrow(
            pose.x, pose.y, 0.35 * np.cos(pose.yaw), 0.35 * np.sin(pose.yaw), width=0.03, color="tab:blue", zorder=5
        )
        ax.plot([], [], color="tab:blue", lw=3, label="approach pose")
    known = np.argwhere(occ != UNKNOWN)
    if len(known):  # frame the explored part, with a margin
        (r0, c0), (r1, c1) = known.min(axis=0), known.max(axis=0)
        res, margin = snapshot.resolution_m, 1.0
        ax.set_xlim(x0 + c0 * res - margin, x0 + (c1 + 1) * res + margin)
        ax.set_ylim(y0 + r0 * res - margin, y0 + (r1 + 1) * res + margin)
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    outcome = "" if report is None else ("  -  success" if report.success else f"  -  {report.failure_reason}")
    ax.set_title((title or "mission") + outcome, fontsize=10)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
