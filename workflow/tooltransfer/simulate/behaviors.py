"""The 6 recorded behaviors as waypoint motions of the tool tip (the table of docs/data.md).

Every recording starts with a 0.5 s pause. A recording shortened by ``length_scale`` is a
time-lapse of the full one: the same waypoints (5 stirring turns, 10 pokes, …) in less
time, while velocities and every speed-dependent effect keep their nominal values, so the
discretized features of a short recording resemble those of a full-length one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: nominal sensor rate of joint_states and wrench (Hz)
FRAME_RATE = 125.0
#: shortest recording written, whatever the length scale (s): 40 frames, 0.32 s of audio
MIN_DURATION_S = 0.32
#: height (m) of the tool tip above the container bottom while stirring
STIR_HEIGHT_M = 0.015
#: tool tip height (m) above the bottom at rest, before poking and while looking
TOP_HEIGHT_M = 0.10
#: lowest tip height (m) of a poke
POKE_BOTTOM_M = 0.02
#: container: inner radius and height (m)
CONTAINER_RADIUS_M = 0.05
CONTAINER_HEIGHT_M = 0.09


@dataclass(frozen=True)
class BehaviorSpec:
    """One behavior's motion: ``kind`` in ``none``, ``circle``, ``twist``, ``whisk``, ``poke``."""

    name: str
    kind: str
    #: full recording length (s), the pause included
    length_s: float
    pause_s: float = 0.5
    #: waypoints: moves of ``point_s`` seconds each
    n_moves: int = 0
    point_s: float = 0.0
    radius_m: float = 0.0
    points_per_turn: int = 10
    #: twist: wrist_3 alternates ±twist_rad at successive waypoints
    twist_rad: float = 0.0
    #: poke: retract time after each poke (s)
    retract_s: float = 0.0
    #: fraction of a move's speed left at its waypoints (1 = no slow-down, 0 = stop)
    waypoint_speed: float = 0.3
    #: tool-tip height above the container bottom while moving in the material (m)
    height_m: float = STIR_HEIGHT_M
    #: what the motion makes sound: weights of sliding friction, the grains' own resonance,
    #: the tool's modes, the container wall and a low body thud
    excitation: tuple[float, float, float, float, float] = (1.0, 0.3, 0.8, 0.3, 0.1)
    #: scales the contact cutoff frequency (sliding contacts are brighter than pressing ones)
    brightness: float = 1.0

    @property
    def motion_s(self) -> float:
        """Nominal time spent moving (s)."""
        return self.length_s - self.pause_s

    @property
    def turns(self) -> float:
        """Turns of the circle (stirring) or of the waypoint pattern."""
        return self.n_moves / self.points_per_turn if self.kind in ("circle", "twist") else 0.0


BEHAVIOR_SPECS: dict[str, BehaviorSpec] = {
    s.name: s
    for s in (
        BehaviorSpec("1-look", "none", 1.25),
        BehaviorSpec("2-stirring-slow", "circle", 50.5, n_moves=50, point_s=1.0, radius_m=0.025),
        BehaviorSpec(
            "3-stirring-fast",
            "circle",
            20.5,
            n_moves=50,
            point_s=0.4,
            radius_m=0.025,
            excitation=(1.0, 0.6, 1.2, 0.5, 0.2),
            brightness=1.2,
        ),
        BehaviorSpec(
            "4-stirring-twist",
            "twist",
            75.5,
            n_moves=50,
            point_s=1.5,
            radius_m=0.02,
            twist_rad=1.0,
            excitation=(1.2, 0.2, 1.6, 0.2, 0.1),
            brightness=1.3,
        ),
        BehaviorSpec(
            "5-whisk",
            "whisk",
            90.5,
            n_moves=100,
            point_s=0.9,
            radius_m=0.025,
            waypoint_speed=0.0,
            height_m=0.038,
            excitation=(0.5, 1.2, 0.6, 1.0, 0.3),
        ),
        BehaviorSpec(
            "6-poke",
            "poke",
            50.9,
            n_moves=10,
            point_s=3.0,
            radius_m=0.02,
            retract_s=2.04,
            excitation=(0.3, 0.8, 1.2, 0.6, 1.0),
            brightness=0.5,
        ),
    )
}


def duration_s(behavior: str, length_scale: float = 1.0) -> float:
    """Length (s) of a recording of ``behavior`` shortened by ``length_scale``."""
    if not length_scale > 0:
        raise ValueError(f"length_scale must be > 0, got {length_scale}")
    return max(BEHAVIOR_SPECS[behavior].length_s * float(length_scale), MIN_DURATION_S)


def n_frames(behavior: str, length_scale: float = 1.0) -> int:
    """Frames on the nominal 125 Hz grid of one recording."""
    return int(round(duration_s(behavior, length_scale) * FRAME_RATE))


@dataclass
class Motion:
    """Tool-tip kinematics on the 125 Hz frame grid (container frame, nominal-time derivatives)."""

    #: nominal time of each frame (s); the recording's real time is ``t_nom / time_lapse``
    t_nom: np.ndarray
    #: tip position (n, 3) relative to the stirring centre, z = height above the bottom (m)
    pos: np.ndarray
    #: tip velocity and acceleration (n, 3) (m/s, m/s^2)
    vel: np.ndarray
    acc: np.ndarray
    #: wrist_3 rotation relative to its rest angle (rad) and its rate (rad/s)
    wrist: np.ndarray
    wrist_vel: np.ndarray
    #: nominal seconds per real second (1 / length_scale unless the minimum length applies)
    time_lapse: float
    #: nominal pause before and duration of the motion (s)
    pause_s: float = 0.5
    motion_s: float = 1.0
    #: poke: index of the poke (0..9) per frame (-1 during the pause); None for other behaviors
    poke_index: np.ndarray | None = None


#: fraction of a stop-to-stop move spent accelerating (and as much decelerating)
RAMP = 0.12


def _ease(u, keep):
    """Eased progress, its derivative and second derivative along one move (u in [0, 1]).

    ``keep`` > 0: a smooth speed dip to ``keep`` at the waypoints (blended moves); ``keep`` = 0:
    a trapezoidal speed profile that stops at the waypoints (moves that reverse).
    """
    if keep > 0:
        a = 1.0 - keep
        w = 2.0 * np.pi * u
        return u - a * np.sin(w) / (2.0 * np.pi), 1.0 - a * np.cos(w), 2.0 * np.pi * a * np.sin(w)
    r = RAMP
    vmax = 1.0 / (1.0 - r)
    acc = vmax / r
    up, down = u < r, u > 1.0 - r
    s = np.where(
        up, 0.5 * acc * u**2, np.where(down, 1.0 - 0.5 * acc * (1.0 - u) ** 2, 0.5 * acc * r**2 + vmax * (u - r))
    )
    ds = np.where(up, acc * u, np.where(down, acc * (1.0 - u), vmax))
    dds = np.where(up, acc, np.where(down, -acc, 0.0))
    return s, ds, dds


def _segments(t_m, n_moves, point_s):
    """Move index and progress u in [0, 1] of motion time ``t_m`` (clipped to the motion)."""
    x = np.clip(t_m / point_s, 0.0, n_moves)
    seg = np.minimum(np.floor(x), n_moves - 1).astype(np.intp)
    return seg, x - seg


def trajectory(behavior: str, length_scale: float = 1.0) -> Motion:
    """Kinematics of one recording of ``behavior`` on its frame grid."""
    spec = BEHAVIOR_SPECS[behavior]
    n = n_frames(behavior, length_scale)
    dur = n / FRAME_RATE
    lapse = spec.length_s / dur
    t_nom = (np.arange(n) + 0.5) / FRAME_RATE * lapse
    t_m = t_nom - spec.pause_s
    moving = t_m >= 0
    pos = np.zeros((n, 3))
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    wrist = np.zeros(n)
    wrist_vel = np.zeros(n)
    poke_index = None
    if spec.kind == "none":
        pos[:, 2] = TOP_HEIGHT_M
    elif spec.kind in ("circle", "twist"):
        seg, u = _segments(np.maximum(t_m, 0), spec.n_moves, spec.point_s)
        s, ds, dds = _ease(u, spec.waypoint_speed)
        step = 2 * np.pi / spec.points_per_turn
        theta = step * (seg + s)
        om = np.where(moving, step * ds / spec.point_s, 0.0)
        al = np.where(moving, step * dds / spec.point_s**2, 0.0)
        r = spec.radius_m
        c, sn = np.cos(theta), np.sin(theta)
        pos[:, 0], pos[:, 1], pos[:, 2] = r * c, r * sn, spec.height_m
        vel[:, 0], vel[:, 1] = -r * sn * om, r * c * om
        acc[:, 0] = -r * c * om**2 - r * sn * al
        acc[:, 1] = -r * sn * om**2 + r * c * al
        if spec.kind == "twist":
            # waypoints alternate +a, -a (starting from 0): each move reverses the wrist
            k = np.arange(spec.n_moves + 1)
            way = np.where(k == 0, 0.0, np.where(k % 2 == 1, 1.0, -1.0)) * spec.twist_rad
            ws, wds, _ = _ease(u, 0.0)
            d = way[seg + 1] - way[seg]
            wrist = np.where(moving, way[seg] + d * ws, 0.0)
            wrist_vel = np.where(moving, d * wds / spec.point_s, 0.0)
    elif spec.kind == "whisk":
        k = np.arange(spec.n_moves // 2)
        ang = 2 * np.pi * k / spec.points_per_turn
        pts = np.stack([np.cos(ang), np.sin(ang)], axis=1) * spec.radius_m
        way = np.concatenate([[[0.0, 0.0]], np.stack([pts, -pts], axis=1).reshape(-1, 2)])
        seg, u = _segments(np.maximum(t_m, 0), spec.n_moves, spec.point_s)
        s, ds, dds = _ease(u, spec.waypoint_speed)
        d = way[seg + 1] - way[seg]
        pos[:, :2] = way[seg] + d * s[:, None]
        vel[:, :2] = np.where(moving[:, None], d * (ds / spec.point_s)[:, None], 0.0)
        acc[:, :2] = np.where(moving[:, None], d * (dds / spec.point_s**2)[:, None], 0.0)
        pos[:, 2] = spec.height_m
    elif spec.kind == "poke":
        cycle = spec.point_s + spec.retract_s
        seg, u = _segments(np.maximum(t_m, 0), spec.n_moves, cycle)
        tc = u * cycle  # time within the cycle
        ang = 2 * np.pi * np.arange(spec.n_moves) / spec.n_moves
        pts = np.stack([np.cos(ang), np.sin(ang)], axis=1) * spec.radius_m
        prev = np.concatenate([[[0.0, 0.0]], pts[:-1]])
        # lateral move to the poke point during the first 30 % of the descent phase
        t_lat = 0.3 * spec.point_s
        ul = np.clip(tc / t_lat, 0, 1)
        ls, lds, ldds = _ease(ul, 0.0)
        d = pts[seg] - prev[seg]
        pos[:, :2] = prev[seg] + d * ls[:, None]
        inlat = moving & (tc < t_lat)
        vel[:, :2] = np.where(inlat[:, None], d * (lds / t_lat)[:, None], 0.0)
        acc[:, :2] = np.where(inlat[:, None], d * (ldds / t_lat**2)[:, None], 0.0)
        # vertical: cosine descent from 20 % to 75 % of the point time, hold, cosine retract
        h = TOP_HEIGHT_M - POKE_BOTTOM_M
        t0, t1, t2 = 0.2 * spec.point_s, 0.75 * spec.point_s, spec.point_s
        down = (tc >= t0) & (tc < t1)
        up = tc >= t2
        ud = np.clip((tc - t0) / (t1 - t0), 0, 1)
        uu = np.clip((tc - t2) / spec.retract_s, 0, 1)
        z = np.where(
            tc < t0,
            TOP_HEIGHT_M,
            np.where(
                tc < t2,
                TOP_HEIGHT_M - h * (1 - np.cos(np.pi * ud)) / 2,
                POKE_BOTTOM_M + h * (1 - np.cos(np.pi * uu)) / 2,
            ),
        )
        vz = np.where(
            down,
            -h * np.pi / (2 * (t1 - t0)) * np.sin(np.pi * ud),
            np.where(up, h * np.pi / (2 * spec.retract_s) * np.sin(np.pi * uu), 0.0),
        )
        az = np.where(
            down,
            -h * np.pi**2 / (2 * (t1 - t0) ** 2) * np.cos(np.pi * ud),
            np.where(up, h * np.pi**2 / (2 * spec.retract_s**2) * np.cos(np.pi * uu), 0.0),
        )
        pos[:, 2] = np.where(moving, z, TOP_HEIGHT_M)
        vel[:, 2] = np.where(moving, vz, 0.0)
        acc[:, 2] = np.where(moving, az, 0.0)
        poke_index = np.where(moving, seg, -1)
    else:  # pragma: no cover - specs are fixed above
        raise ValueError(f"unknown motion kind {spec.kind!r}")
    return Motion(t_nom, pos, vel, acc, wrist, wrist_vel, lapse, spec.pause_s, max(spec.motion_s, 1e-9), poke_index)
