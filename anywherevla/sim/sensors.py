"""Sensor models of the simulated HermesBot: the VLP-16 LiDAR (ray cast with Open3D over the MuJoCo
model's current geometry) and RGB-D / instance cameras rendered by MuJoCo.
"""

from __future__ import annotations

import mujoco
import numpy as np
import open3d as o3d

from anywherevla.sim.params import LidarModel


def _primitive_mesh(geom_type: int, size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a MuJoCo primitive in its own frame."""
    if geom_type == mujoco.mjtGeom.mjGEOM_BOX:
        mesh = o3d.geometry.TriangleMesh.create_box(*(2 * size[:3]))
        mesh.translate(-size[:3])
    elif geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        mesh = o3d.geometry.TriangleMesh.create_cylinder(radius=size[0], height=2 * size[1], resolution=20, split=1)
    elif geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        mesh = o3d.geometry.TriangleMesh.create_sphere(radius=size[0], resolution=10)
    elif geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        cyl = o3d.geometry.TriangleMesh.create_cylinder(radius=size[0], height=2 * size[1], resolution=16, split=1)
        top = o3d.geometry.TriangleMesh.create_sphere(radius=size[0], resolution=8).translate((0, 0, size[1]))
        bottom = o3d.geometry.TriangleMesh.create_sphere(radius=size[0], resolution=8).translate((0, 0, -size[1]))
        mesh = cyl + top + bottom
    else:
        raise ValueError(f"LiDAR ray casting does not support MuJoCo geom type {geom_type}")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.triangles, dtype=np.int32)


class GeometrySet:
    """Triangle meshes of a set of MuJoCo geoms, posed from the simulation state."""

    def __init__(self, model: mujoco.MjModel, geom_ids: np.ndarray):
        self.geom_ids = np.asarray(geom_ids, dtype=np.int32)
        verts, tris, owner_v, owner_t = [], [], [], []
        offset = 0
        for k, gid in enumerate(self.geom_ids):
            v, t = _primitive_mesh(int(model.geom_type[gid]), model.geom_size[gid])
            verts.append(v)
            tris.append(t + offset)
            owner_v.append(np.full(len(v), k))
            owner_t.append(np.full(len(t), gid))
            offset += len(v)
        self.local_vertices = np.concatenate(verts) if verts else np.zeros((0, 3))
        self.triangles = np.concatenate(tris) if tris else np.zeros((0, 3), np.int32)
        self.vertex_owner = np.concatenate(owner_v) if owner_v else np.zeros(0, np.int64)
        self.triangle_geom = np.concatenate(owner_t) if owner_t else np.zeros(0, np.int32)

    def world_vertices(self, data: mujoco.MjData) -> np.ndarray:
        rot = data.geom_xmat[self.geom_ids].reshape(-1, 3, 3)[self.vertex_owner]
        pos = data.geom_xpos[self.geom_ids][self.vertex_owner]
        return np.einsum("nij,nj->ni", rot, self.local_vertices) + pos

    def scene(self, data: mujoco.MjData) -> o3d.t.geometry.RaycastingScene:
        scene = o3d.t.geometry.RaycastingScene()
        if len(self.triangles):
            scene.add_triangles(
                o3d.core.Tensor(self.world_vertices(data).astype(np.float32)),
                o3d.core.Tensor(self.triangles.astype(np.uint32)),
            )
        return scene


class LidarSimulator:
    """Casts the VLP-16's rays against static geometry (built once) and moving geometry (per scan)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        lidar_site: str,
        spec: LidarModel,
        exclude_geoms: tuple[str, ...] = (),
    ):
        self.model = model
        self.spec = spec
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, lidar_site)
        excluded = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in exclude_geoms}
        visible = [
            g for g in range(model.ngeom) if g not in excluded and model.geom_contype[g] | model.geom_conaffinity[g]
        ]
        # geoms welded to the world never move: their scene is built once
        body = model.geom_bodyid
        static = [g for g in visible if model.body_weldid[body[g]] == 0 and model.body_mocapid[body[g]] < 0]
        dynamic = sorted(set(visible) - set(static))
        self.static = GeometrySet(model, np.array(static))
        self.dynamic = GeometrySet(model, np.array(dynamic))
        self._static_scene = self.static.scene(data)
        elev = np.radians(spec.elevations_deg())
        azim = np.radians(spec.azimuths_deg())
        az, el = np.meshgrid(azim, elev)  # (rings, azimuths)
        self.ring = np.repeat(np.arange(spec.num_rings, dtype=np.uint8)[:, None], len(azim), axis=1).ravel()
        self.azimuth_deg = np.degrees(az).astype(np.float32).ravel()
        self.directions = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1).reshape(
            -1, 3
        )

    @property
    def num_rays(self) -> int:
        return len(self.directions)

    def scan(
        self, data: mujoco.MjData, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Points in the LiDAR frame, their ring, azimuth (deg) and the MuJoCo geom each one hit."""
        origin = data.site_xpos[self.site_id]
        rot = data.site_xmat[self.site_id].reshape(3, 3)
        dirs_world = self.directions @ rot.T
        rays = np.concatenate([np.broadcast_to(origin, dirs_world.shape), dirs_world], axis=1).astype(np.float32)
        rays_t = o3d.core.Tensor(rays)
        hit_static = self._static_scene.cast_rays(rays_t)
        t = hit_static["t_hit"].numpy()
        prim = hit_static["primitive_ids"].numpy()
        geom = np.full(len(t), -1, dtype=np.int32)
        ok = np.isfinite(t)
        geom[ok] = self.static.triangle_geom[prim[ok]]
        if len(self.dynamic.triangles):
            hit_dyn = self.dynamic.scene(data).cast_rays(rays_t)
            t_dyn = hit_dyn["t_hit"].numpy()
            closer = t_dyn < t
            t = np.where(closer, t_dyn, t)
            geom[closer] = self.dynamic.triangle_geom[hit_dyn["primitive_ids"].numpy()[closer]]
        t = t + rng.normal(0.0, self.spec.range_noise_std_m, size=t.shape).astype(np.float32)
        valid = np.isfinite(t) & (t >= self.spec.min_range_m) & (t <= self.spec.max_range_m)
        points = (self.directions[valid] * t[valid, None]).astype(np.float32)
        return points, self.ring[valid], self.azimuth_deg[valid], geom[valid]


class CameraRenderer:
    """MuJoCo offscreen rendering (EGL headless) of RGB, depth and segmentation images."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int):
        # A small scene buffer: segmentation decoding walks the whole buffer, 10 000 geoms by default.
        self.renderer = mujoco.Renderer(model, height=height, width=width, max_geom=max(500, 2 * model.ngeom))
        self.model = model

    def rgb(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        self.renderer.update_scene(data, camera=camera)
        return self.renderer.render().copy()

    def depth(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        self.renderer.enable_depth_rendering()
        try:
            self.renderer.update_scene(data, camera=camera)
            return self.renderer.render().astype(np.float32)
        finally:
            self.renderer.disable_depth_rendering()

    def geom_ids(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """Per-pixel MuJoCo geom id, -1 where no geom is seen."""
        self.renderer.enable_segmentation_rendering()
        try:
            self.renderer.update_scene(data, camera=camera)
            seg = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        ids = seg[..., 0].astype(np.int32)
        ids[seg[..., 1] != int(mujoco.mjtObj.mjOBJ_GEOM)] = -1
        return ids

    def close(self) -> None:
        self.renderer.close()


def noisy_depth(
    depth_m: np.ndarray,
    rng: np.random.Generator,
    min_m: float = 0.28,
    max_m: float = 10.0,
    noise_at_1m_m: float = 0.004,
) -> np.ndarray:
    """D435-like depth: error growing with the square of the distance, 1 mm steps, 0 outside the range."""
    sigma = 0.001 + noise_at_1m_m * depth_m**2
    noisy = depth_m + rng.normal(size=depth_m.shape).astype(np.float32) * sigma
    noisy = np.round(noisy * 1000.0) / 1000.0
    noisy[(depth_m < min_m) | (depth_m > max_m)] = 0.0
    return noisy.astype(np.float32)


def mujoco_camera_to_optical(rot: np.ndarray) -> np.ndarray:
    """MuJoCo camera axes (x right, y up, looking along -z) -> OpenCV optical axes (y down, z forward)."""
    return rot @ np.diag([1.0, -1.0, -1.0])
