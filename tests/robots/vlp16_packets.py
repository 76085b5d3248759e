"""VLP-16 data packets for a synthetic scene, built from the sensor's published manual (not from the
decoder under test): the packet layout, the lasers' elevations and vertical offsets, the firing timing.

Layout: 12 blocks of (flag 0xFFEE, azimuth u16 in 0.01 deg, 32 x (distance u16 in 2 mm, reflectivity
u8)) = 1200 bytes, then the timestamp (u32, microseconds past the hour, of the first firing), the return
mode (0x37 strongest) and the model (0x22 VLP-16): 1206 bytes. Each block holds two firing sequences of
the 16 lasers; a laser fires every 2.304 us, a sequence every 55.296 us, so a block spans 110.592 us.
The azimuth of a firing is the block's, interpolated toward the next block's by its time in the block.
A laser's beam leaves the sensor ``vertical offset`` above the origin: point = offset_z + range * dir.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

# Laser id -> elevation (deg) and vertical offset (mm), VLP-16 manual, table "laser firing order".
ELEVATION_DEG = np.array([-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15], dtype=float)
VERTICAL_OFFSET_MM = np.array(
    [11.2, -0.7, 9.7, -2.2, 8.1, -3.7, 6.6, -5.1, 5.1, -6.6, 3.7, -8.1, 2.2, -9.7, 0.7, -11.2], dtype=float
)
FIRING_US, SEQUENCE_US, BLOCK_US = 2.304, 55.296, 110.592
DISTANCE_UNIT_M = 0.002
RPM = 600.0


@dataclass(frozen=True)
class Firing:
    """What one packet's firings should decode to (one entry per laser return that hits something)."""

    xyz: np.ndarray  # (N, 3) metres, sensor frame (x forward, y left, z up)
    ring: np.ndarray  # (N,) 0 = lowest laser
    time_us: np.ndarray  # (N,) device time of the firing (microseconds, may pass the hour)


class Room:
    """Walls of an axis-aligned room around the sensor, the floor, an open strip (a window: no return)
    above ``window_z_m`` on the walls, and a table-sized box."""

    def __init__(self):
        self.lo = np.array([-3.0, -2.5, -1.08])
        self.hi = np.array([4.0, 3.5, 50.0])
        self.window_z_m = 1.0
        self.box_lo = np.array([1.0, -0.4, -1.08])
        self.box_hi = np.array([1.6, 0.4, -0.35])

    def ranges(self, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Distance along each ray to the first surface, 0 where the beam leaves through the window."""
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / direction
            # leaving the room: the nearest plane ahead on each axis
            t_room = np.min(np.maximum((self.lo - origin) * inv, (self.hi - origin) * inv), axis=1)
            # entering the box (slab method)
            t0, t1 = (self.box_lo - origin) * inv, (self.box_hi - origin) * inv
            t_near = np.max(np.minimum(t0, t1), axis=1)
            t_far = np.min(np.maximum(t0, t1), axis=1)
        hits_box = (t_near <= t_far) & (t_near > 0)
        t = np.where(hits_box & (t_near < t_room), t_near, t_room)
        z = origin[:, 2] + t * direction[:, 2]
        on_wall = ~(hits_box & (t_near < t_room)) & (z > self.lo[2] + 1e-6)
        return np.where(on_wall & (z > self.window_z_m), 0.0, t)


def beam(elevation_deg: np.ndarray, azimuth_deg: np.ndarray) -> np.ndarray:
    """Unit beam directions; the VLP-16's azimuth runs clockwise seen from above, 0 = forward (x)."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    return np.stack([np.cos(el) * np.cos(az), -np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def packet_stream(scene: Room, start_azimuth_deg: float, n_packets: int, start_time_us: int):
    """(bytes, Firing) for consecutive packets of a sensor spinning at 600 rpm."""
    deg_per_us = RPM * 360.0 / 60.0 / 1e6
    laser = np.tile(np.arange(16), 2)
    sequence = np.repeat([0, 1], 16)
    offset_in_block_us = sequence * SEQUENCE_US + laser * FIRING_US
    out = []
    for k in range(n_packets):
        t_packet_us = start_time_us + k * 12 * BLOCK_US
        block_az_cdeg = [
            round((start_azimuth_deg + deg_per_us * (k * 12 + b) * BLOCK_US) * 100) % 36000 for b in range(13)
        ]
        body = bytearray()
        xyz, ring, times = [], [], []
        for b in range(12):
            delta = (block_az_cdeg[b + 1] - block_az_cdeg[b]) % 36000
            az = block_az_cdeg[b] / 100 + delta / 100 * offset_in_block_us / BLOCK_US
            origin = np.zeros((32, 3))
            origin[:, 2] = VERTICAL_OFFSET_MM[laser] / 1000
            direction = beam(ELEVATION_DEG[laser], az)
            t = scene.ranges(origin, direction)
            units = np.rint(t / DISTANCE_UNIT_M).astype(int)
            body += b"\xff\xee" + struct.pack("<H", block_az_cdeg[b])
            for u in units:
                body += struct.pack("<HB", int(u), 40)
            hit = units > 0
            xyz.append(origin[hit] + direction[hit] * (units[hit] * DISTANCE_UNIT_M)[:, None])
            ring.append(np.argsort(np.argsort(ELEVATION_DEG))[laser[hit]])
            times.append(t_packet_us + b * BLOCK_US + offset_in_block_us[hit])
        timestamp = int(round(t_packet_us)) % 3_600_000_000
        body += struct.pack("<I", timestamp) + bytes([0x37, 0x22])
        assert len(body) == 1206
        out.append((bytes(body), Firing(np.concatenate(xyz), np.concatenate(ring), np.concatenate(times))))
    return out


def turn_starts(packets: list[bytes]) -> list[int]:
    """Indices of the packets whose first block is the first past azimuth 0 (a new turn)."""
    first = [struct.unpack_from("<H", p, 2)[0] for p in packets]
    return [k for k in range(1, len(packets)) if first[k] < first[k - 1]]
