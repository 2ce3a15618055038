"""Synthesis of one recording's audio, joint states and wrench from object × tool × behavior.

The model, per 125 Hz frame of the tool-tip motion (:mod:`.behaviors`):

- the material resists the tool: granular Coulomb-like drag (density × friction × depth² ×
  swept width; rising with speed for rate-sensitive materials, near the wall, as the bulk
  compacts; round grains roll away near the surface), added mass on accelerations, viscous
  drag and sloshing of liquids, jamming spikes of coarse hard grains caught by the tool,
  penetration resistance and a surface impact when poking, a torque against twisting that
  grows with how much the grains interlock;
- the tool shapes that: porous tools (fork tines, whisk wires) let small grains through,
  narrow tools drag coarse grains along, each tool catches grains of its own size best; the
  force reaches the wrist low-passed and saturated if the tool is deformable, sharp if stiff,
  rotated by how the tool sits in the gripper; the sensor adds the gripper's weight (rotating
  with wrist_3), a bias, drift and noise;
- joint currents are a gravity-loaded baseline plus inertia, joint friction and the
  transmitted load (through the tool's length on the wrist joints); positions follow the tip
  through a fixed pose Jacobian;
- audio is a sum of contact events (Poisson in time; rate and loudness set by grain size,
  density, hardness, swept width and speed) filtered by a contact low-pass and a mix of
  sliding friction, the grains' resonance, the tool's structural modes, the container and a
  low thud whose weights depend on the behavior and the tool, plus liquid bubbles, poke
  impacts, the tool scraping the container wall, servo whine and rumble that follow the joint
  speed, background sounds of the lab and room noise.

Randomness comes from two generators: one per trial (what the behaviors of one trial share:
fill level, container position, part of the material's state and of the gains) and one per
recording (everything else: sensor bias and noise, gains, acoustic path, events).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace
from functools import cache, lru_cache

import numpy as np
from scipy import fft as sfft
from scipy.signal import lfilter

from tooltransfer.simulate.behaviors import (
    CONTAINER_HEIGHT_M,
    CONTAINER_RADIUS_M,
    FRAME_RATE,
    TOP_HEIGHT_M,
    BehaviorSpec,
    Motion,
)
from tooltransfer.simulate.objects import ObjectProps
from tooltransfer.simulate.tools import ToolProps, catch, swept_width

SAMPLE_RATE = 16000
SAMPLES_PER_FRAME = int(SAMPLE_RATE / FRAME_RATE)  # 128
GRAVITY = 9.81
#: fraction of frames the recorder drops (125 Hz nominal -> ~124.4 Hz effective)
DROP_FRACTION = 0.005
#: receive-time jitter of a stamp (s)
STAMP_JITTER_S = 4e-4

#: joint order of joint_states: elbow, shoulder_lift, shoulder_pan, wrist_1, wrist_2, wrist_3
REST_POSE = np.array([2.31, -0.55, -0.67, 3.50, -4.13, 3.98])
#: joint displacement (rad) per tip displacement (m) along x, y, z, around the rest pose
POSE_JACOBIAN = np.array(
    [
        [1.6, 0.5, 0.6],
        [-1.2, 0.4, 2.4],
        [0.3, 1.8, 0.0],
        [-0.5, -0.4, -3.5],
        [0.2, -0.8, 0.6],
        [0.1, 0.6, 0.0],
    ]
)
#: gravity-loaded motor currents (A) at the rest pose, and their change per rad of the joint
EFFORT_BASE = np.array([0.90, 2.15, 2.30, 0.30, 0.00, 0.00])
EFFORT_POSE_GAIN = np.array([0.8, 1.5, 0.0, 0.5, 0.2, 0.0])
#: extra current per kg of tool held
EFFORT_PER_KG = np.array([1.0, 1.5, 0.0, 0.3, 0.0, 0.0])
#: inertia (A per rad/s^2), joint friction (A), current per N of tip force (x, y, z)
EFFORT_INERTIA = np.array([0.5, 0.8, 0.3, 0.1, 0.1, 0.06])
EFFORT_FRICTION = np.array([0.22, 0.28, 0.18, 0.10, 0.08, 0.35])
EFFORT_PER_N = np.array(
    [
        [0.012, -0.004, -0.015],
        [-0.010, 0.003, 0.018],
        [0.002, 0.014, 0.000],
        [0.006, -0.002, 0.004],
        [0.001, 0.005, 0.000],
        [0.000, 0.002, 0.000],
    ]
)
#: wrist_3 current per N·m of twisting torque; wrist_1/2 current per N·m of bending moment
EFFORT_PER_NM = 18.0
EFFORT_PER_NM_WRIST = 0.06
EFFORT_NOISE = np.array([0.04, 0.05, 0.04, 0.02, 0.02, 0.02])
#: gripper + flange mass seen by the wrist sensor (kg) and its tilt from the sensor axis (rad)
GRIPPER_KG = 0.9
SENSOR_TILT = 0.35
FORCE_NOISE_N = 0.6

#: constants of the material model (see module docstring)
K_GRANULAR = 45.0  # Coulomb drag factor
V_REF = 0.03  # reference tip speed (m/s)
K_VISCOUS = 2500.0  # viscous drag factor (N per Pa·s per m/s per m)
K_PENETRATION = 700.0  # granular intrusion factor
K_ADDED_MASS = 500.0  # added-mass factor of the material moved with the tool
K_SIDE = 0.3  # face friction relative to tip resistance when poking
K_TWIST = 15.0  # twisting torque factor
K_JAM_RATE = 2.0  # jamming spikes per second at V_REF
K_JAM_AMP = 16.0  # jamming spike amplitude factor (N)
K_IMPACT = 120.0  # poke impact factor (N per m/s)
SPIKE_TAU_S = 0.02
#: audio constants
K_EVENT_RATE = 450.0  # contact events per second (1 mm grains, 2 cm tool, 3 cm deep, V_REF)
K_EVENT_AMP = 0.15
K_LIQUID_RATE = 40.0
K_LIQUID_AMP = 0.4
K_IMPACT_AMP = 4.0
K_SCRAPE_RATE = 250.0
K_SCRAPE_AMP = 0.08
ROOM_NOISE = 0.0015
HUM_AMP = 0.002
CONTAINER_MODE = (1150.0, 4.0)
RUMBLE_RATIO = 1.0
BACKGROUND_RATE = 0.05  # background sounds per second
BACKGROUND_AMP = 0.008
AUDIO_GAIN = 3.0
#: trial-to-trial change of the acoustic path from container to microphone (log gain per band)
EQ_BANDS = 6
EQ_SPREAD = 0.7
_EQ_F = np.geomspace(100.0, 8000.0, EQ_BANDS)
#: detuning of the grains' resonance between recordings (one of these factors each)
RESONANCE_DETUNE = (0.88, 0.94, 1.0, 1.06, 1.12)
N_VARIANTS = len(RESONANCE_DETUNE)


@dataclass(frozen=True)
class Conditions:
    """Conditions of one recording: some shared by the behaviors of a trial (the container's
    set-up: fill level, position, how the material was poured), the rest drawn per recording
    (the arm's pose and the material's state differ between behaviors, sensors drift)."""

    fill: float
    offset: np.ndarray  # container offset from the stirring centre (m), (2,)
    packing: float  # multiplies granular resistance
    activity: float  # multiplies event rates (how settled the material is)
    audio_gain: float
    room_noise: float
    hum_gain: float
    force_gain: float
    force_bias: np.ndarray  # (3,) N
    effort_bias: np.ndarray  # (6,) A
    pose_offset: np.ndarray  # (6,) rad
    eq: np.ndarray  # (EQ_BANDS,) acoustic path gain (log) at log-spaced frequencies


def draw_conditions(
    rng_trial: np.random.Generator, rng: np.random.Generator, obj: ObjectProps, variability: float = 1.0
) -> Conditions:
    """Random conditions of one recording; ``variability`` scales every spread.

    ``rng_trial`` draws what the behaviors of one trial share, ``rng`` the rest.
    """
    v = float(variability)
    t = rng_trial.standard_normal(9)
    r = rng.standard_normal(21 + EQ_BANDS)
    fill = float(np.clip(obj.fill * (1 + 0.08 * v * t[0]), 0.15, 0.95))
    return Conditions(
        fill=fill,
        offset=0.004 * v * t[1:3],
        packing=float(np.exp(v * (0.12 * t[3] + 0.15 * r[0]))),
        activity=float(np.exp(v * (0.2 * t[4] + 0.3 * r[1]))),
        audio_gain=float(np.exp(v * (0.25 * t[5] + 0.3 * r[2]))),
        room_noise=float(np.exp(0.3 * r[3])),
        hum_gain=float(np.exp(0.3 * r[4])),
        force_gain=float(np.exp(0.1 * v * r[5])),
        force_bias=v * (2.0 * t[6] + 3.5 * r[6:9]),
        effort_bias=np.array([0.06, 0.06, 0.04, 0.02, 0.02, 0.02]) * v * r[9:15],
        pose_offset=0.005 * (t[7] + r[15:21]),
        eq=v * (0.2 * t[8] + EQ_SPREAD * r[21 : 21 + EQ_BANDS]),
    )


# ------------------------------------------------------------------------------------ material
@dataclass
class Interaction:
    """Per-frame interaction of tool and material: forces on the tool in the container frame."""

    depth: np.ndarray  # immersion depth of the tip (m)
    speed: np.ndarray  # horizontal tip speed (m/s, nominal)
    force: np.ndarray  # (n, 3) smooth resistance (N), z up
    spikes: np.ndarray  # (n, 3) jamming spikes and impacts (N)
    torque: np.ndarray  # (n,) twisting torque about the tool axis (N·m)
    impact_frames: np.ndarray  # frames where a poke hits the surface
    impact_speed: np.ndarray  # downward speed (m/s) at those frames
    wall_gap: np.ndarray  # distance (m) between the tool's edge and the container wall


def _spike_kernel() -> np.ndarray:
    """Unit-peak alpha-function pulse sampled on the frame grid."""
    tau = max(SPIKE_TAU_S * FRAME_RATE, 0.5)
    t = np.arange(int(np.ceil(8 * tau)) + 1, dtype=float)
    k = (t / tau) * np.exp(1 - t / tau)
    return k / k.max()


def interact(
    motion: Motion, obj: ObjectProps, tool: ToolProps, state: Conditions, rng: np.random.Generator
) -> Interaction:
    """Forces the material exerts on the tool along one recording's motion."""
    n = motion.t_nom.shape[0]
    pos, vel = motion.pos, motion.vel
    surface = state.fill * CONTAINER_HEIGHT_M if obj.kind != "none" else 0.0
    depth = np.clip(surface - (pos[:, 2] - tool.reach_m), 0.0, None)
    vxy = vel[:, :2]
    speed = np.hypot(vxy[:, 0], vxy[:, 1])
    direction = -vxy / np.maximum(speed, 1e-4)[:, None] * np.tanh(speed / 0.002)[:, None]
    rel = pos[:, :2] + state.offset
    rad = np.hypot(rel[:, 0], rel[:, 1])
    wall_gap = CONTAINER_RADIUS_M - (rad + tool.width_m / 2)
    width = swept_width(tool, obj.grain_mm if obj.is_granular else 0.0)
    rho = obj.density * 1000.0
    force = np.zeros((n, 3))
    torque = np.zeros(n)
    spikes = np.zeros((n, 3))
    wrist_rate = np.abs(motion.wrist_vel)
    if obj.is_granular:
        wall = 1.0 + 2.5 * np.clip(rad / CONTAINER_RADIUS_M, 0, 1) ** 4
        progress = np.clip((motion.t_nom - motion.pause_s) / motion.motion_s, 0.0, 1.0)
        packing = state.packing * (1.0 + obj.consolidation * progress)
        # near the surface round grains roll away instead of resisting
        surface_layer = np.clip(1.0 - depth / 0.02, 0.0, 1.0)
        mu = obj.friction * (1.0 - 0.8 * obj.roundness * surface_layer)
        coul = K_GRANULAR * rho * GRAVITY * mu * packing * width * depth**2 * wall
        # rate-dependent (inertial) part: matters at the fast speeds
        mag = coul * (1.0 + obj.rate_sensitivity * (speed / V_REF) ** 2)
        force[:, :2] = mag[:, None] * direction
        force[:, 2] = obj.lift * mag
        # added mass: the material moved along with the tool resists its accelerations
        force[:, :2] -= (K_ADDED_MASS * rho * width * depth**2)[:, None] * motion.acc[:, :2]
        # twisting: interlocking (angular) grains resist the tool's rotation
        interlock = obj.friction * (1.0 - 0.8 * obj.roundness) + 0.1
        tw = K_TWIST * rho * GRAVITY * interlock * packing * depth**2 * tool.twist_radius_m**2
        torque = -tw * np.tanh(motion.wrist_vel / 0.05) * (1.0 + 0.4 * wrist_rate)
        # penetration resistance while the tip is below the surface (poke), up on descent
        vz = vel[:, 2]
        # tip resistance plus friction on the faces of the part already in the material
        engaged = tool.tip_area_m2 * depth + K_SIDE * tool.width_m * depth**2
        pen = K_PENETRATION * rho * GRAVITY * obj.friction * packing * engaged
        if motion.poke_index is not None:
            # pushing in: full resistance; holding: the jammed bulk keeps most of it;
            # pulling out: face friction drags the tool down
            force[:, 2] += np.where(vz < -1e-4, pen, np.where(vz <= 1e-4, 0.7 * pen, -0.25 * pen))
        # jamming: large grains caught between the tool and the bulk
        if obj.grain_mm >= 2.5:
            sweep = speed + 0.5 * np.abs(vz) + 0.5 * wrist_rate * tool.twist_radius_m
            rate = (
                K_JAM_RATE
                * state.activity
                * (1 - 0.7 * obj.roundness)
                * (width / 0.02)
                * catch(tool, obj.grain_mm)
                * (sweep / V_REF)
                * np.clip(depth / 0.03, 0, 1.5)
                * (depth > 0.005)
            )
            counts = rng.poisson(rate / FRAME_RATE)
            idx = np.repeat(np.arange(n), counts)
            if idx.size:
                amp = (
                    K_JAM_AMP
                    * obj.hardness
                    * np.sqrt(obj.density)
                    * (obj.grain_mm / 10) ** 0.7
                    * np.sqrt(width / 0.02)
                    * np.clip(depth[idx] / 0.03, 0, 1.5)
                    * (0.3 + np.minimum(sweep[idx] / V_REF, 2.5))
                    * np.minimum(rng.lognormal(0.0, 0.45, idx.size), 4.0)
                )
                ang = rng.normal(0.0, 0.5, idx.size)
                d = direction[idx]
                c, s = np.cos(ang), np.sin(ang)
                dx = c * d[:, 0] - s * d[:, 1]
                dy = s * d[:, 0] + c * d[:, 1]
                dz = np.where(np.abs(vz[idx]) > speed[idx], 1.0, 0.3)
                imp = np.zeros((n, 3))
                for axis, comp in enumerate((dx, dy, dz)):
                    imp[:, axis] = np.bincount(idx, weights=amp * comp, minlength=n)
                spikes += lfilter(_spike_kernel(), [1.0], imp, axis=0)
    elif obj.is_liquid:
        mag = K_VISCOUS * obj.viscosity * speed * depth + 0.5 * rho * width * depth * speed**2 * 40
        force[:, :2] = mag[:, None] * direction
        # sloshing: a wave at the container's first mode, driven by the motion
        f_slosh = 3.2
        slosh = 0.8 * rho / 1000 / (1 + 20 * obj.viscosity) * (width / 0.02) * np.clip(speed / V_REF, 0, 3)
        ph = 2 * np.pi * f_slosh * motion.t_nom + rng.uniform(0, 2 * np.pi)
        force[:, 0] += slosh * np.cos(ph)
        force[:, 1] += slosh * np.sin(ph)
        force[:, 2] = rho * GRAVITY * width * 0.002 * depth  # buoyancy
        torque = -(
            K_VISCOUS * 0.02 * obj.viscosity * depth * tool.twist_radius_m**2 * motion.wrist_vel
            + 0.01 * rho / 1000 * np.tanh(motion.wrist_vel) * depth / 0.03
        )
    # poke impacts: the tip crossing the surface downwards
    impact_frames = np.zeros(0, dtype=np.intp)
    impact_speed = np.zeros(0)
    if motion.poke_index is not None and obj.kind != "none":
        inside = depth > 0
        entering = np.flatnonzero(inside[1:] & ~inside[:-1]) + 1
        entering = entering[vel[entering, 2] < 0]
        impact_frames = entering
        impact_speed = -vel[entering, 2]
        if entering.size:
            hard = obj.hardness if obj.is_granular else 0.05
            amp = (
                K_IMPACT
                * impact_speed
                * np.sqrt(hard * obj.density)
                * np.sqrt(tool.tip_area_m2 / 1e-4)
                * (0.4 + 0.6 * tool.stiffness)
                * rng.lognormal(0.0, 0.25, entering.size)
            )
            imp = np.zeros(n)
            imp[entering] = amp
            spikes[:, 2] += lfilter(_spike_kernel(), [1.0], imp)
    return Interaction(depth, speed, force, spikes, torque, impact_frames, impact_speed, wall_gap)


def transmit(force: np.ndarray, tool: ToolProps) -> np.ndarray:
    """Force as it reaches the wrist through the tool: low-passed and saturated if deformable."""
    a = 1.0 - np.exp(-1.0 / (FRAME_RATE * tool.lowpass_s))
    y = lfilter([a], [1.0, a - 1.0], force, axis=0)
    return tool.saturation_n * np.tanh(y / tool.saturation_n)


# ------------------------------------------------------------------------------ joints, wrench
def joint_states(
    motion: Motion,
    load: np.ndarray,
    torque: np.ndarray,
    tool: ToolProps,
    state: Conditions,
    rng: np.random.Generator,
    variability: float = 1.0,
):
    """Positions, velocities, efforts (n, 6) of the arm following ``motion`` under ``load``."""
    n = motion.t_nom.shape[0]
    rest = np.array([0.0, 0.0, TOP_HEIGHT_M])
    dq = (motion.pos - rest) @ POSE_JACOBIAN.T
    position = REST_POSE + state.pose_offset + dq
    position[:, 5] += motion.wrist
    velocity = motion.vel @ POSE_JACOBIAN.T
    velocity[:, 5] += motion.wrist_vel
    accel = motion.acc @ POSE_JACOBIAN.T
    accel[:, 5] += np.gradient(motion.wrist_vel) * FRAME_RATE / motion.time_lapse
    effort = (
        EFFORT_BASE
        + EFFORT_PER_KG * tool.mass_kg
        + state.effort_bias
        + EFFORT_POSE_GAIN * dq
        + EFFORT_INERTIA * accel
        + EFFORT_FRICTION * np.tanh(velocity / 0.004) * (np.abs(velocity) > 0)
    )
    # the tip force acts on the wrist joints through the tool's length (in the tool's frame)
    c, s = np.cos(motion.wrist + tool.mount_yaw), np.sin(motion.wrist + tool.mount_yaw)
    effort += load @ EFFORT_PER_N.T
    effort[:, 3] += tool.length_m * EFFORT_PER_NM_WRIST * (c * load[:, 0] + s * load[:, 1])
    effort[:, 4] += tool.length_m * EFFORT_PER_NM_WRIST * (-s * load[:, 0] + c * load[:, 1])
    effort[:, 5] += EFFORT_PER_NM * torque
    # sensor noise: white plus a slow wander
    wander = np.cumsum(rng.standard_normal((n, 6)), axis=0) * 0.002 / np.sqrt(max(n / 1000, 1))
    effort += EFFORT_NOISE * rng.standard_normal((n, 6)) * np.sqrt(variability) + wander
    position += 2e-5 * rng.standard_normal((n, 6))
    velocity += np.array([1e-4, 1e-4, 1e-4, 3e-3, 4e-3, 2e-3]) * rng.standard_normal((n, 6))
    return position, velocity, effort


def wrench(
    motion: Motion,
    load: np.ndarray,
    torque: np.ndarray,
    tool: ToolProps,
    state: Conditions,
    rng: np.random.Generator,
    variability: float = 1.0,
):
    """Force and torque (n, 3) read by the wrist sensor (tool frame, rotating with wrist_3)."""
    n = motion.t_nom.shape[0]
    phi = motion.wrist + tool.mount_yaw
    c, s = np.cos(phi), np.sin(phi)
    # the load in the sensor frame: horizontal components rotate with the wrist and the way
    # the tool is held, up -> -z, then the tool's tilt in the gripper mixes z into x
    f = np.empty((n, 3))
    f[:, 0] = c * load[:, 0] + s * load[:, 1]
    f[:, 1] = -s * load[:, 0] + c * load[:, 1]
    f[:, 2] = -load[:, 2]
    ct, st = np.cos(tool.mount_tilt), np.sin(tool.mount_tilt)
    f[:, 0], f[:, 2] = ct * f[:, 0] + st * f[:, 2], -st * f[:, 0] + ct * f[:, 2]
    f *= state.force_gain
    # weight of gripper and tool, slightly tilted from the sensor axis
    w = (GRIPPER_KG + tool.mass_kg) * GRAVITY
    f[:, 0] += w * np.sin(SENSOR_TILT) * c
    f[:, 1] += -w * np.sin(SENSOR_TILT) * s
    f[:, 2] += w * np.cos(SENSOR_TILT)
    drift = np.linspace(0, 1, n)[:, None] * rng.normal(0, 1.0 * variability, 3)
    f += state.force_bias + drift + FORCE_NOISE_N * np.sqrt(variability) * rng.standard_normal((n, 3))
    lever = np.array([0.12, 0.12, 0.0])
    tq = np.empty((n, 3))
    tq[:, 0] = -lever[0] * f[:, 1]
    tq[:, 1] = lever[1] * f[:, 0]
    tq[:, 2] = torque * state.force_gain
    tq += 0.05 * rng.standard_normal((n, 3))
    return f, tq


def stamps(n: int, t0: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Receive times of a 125 Hz stream starting at ``t0`` (s) with drops and jitter.

    Returns the kept frame indices and their stamps.
    """
    keep = rng.random(n) >= DROP_FRACTION
    keep[0] = keep[-1] = True
    idx = np.flatnonzero(keep)
    t = t0 + idx / FRAME_RATE + np.abs(rng.normal(0.0, STAMP_JITTER_S, idx.size))
    return idx, np.maximum.accumulate(t)


# ----------------------------------------------------------------------------------------- audio
def _resonance(f: np.ndarray, f0: float, q: float) -> np.ndarray:
    """Complex band-pass response of a damped resonator (unit gain at ``f0``)."""
    x = f / f0
    return (1j * x / q) / (1.0 - x**2 + 1j * x / q)


def _train(
    rate: np.ndarray, amp: np.ndarray, rng: np.random.Generator, n_samples: int, sigma: float = 0.7
) -> np.ndarray | None:
    """Impulse train of Poisson events: ``rate`` (events/s) and mean amplitude per frame."""
    counts = rng.poisson(np.clip(rate, 0, None) / FRAME_RATE)
    total = int(counts.sum())
    if total == 0:
        return None
    frame = np.repeat(np.arange(rate.shape[0]), counts)
    pos = ((frame + rng.random(total)) * SAMPLES_PER_FRAME).astype(np.intp)
    pos = np.minimum(pos, n_samples - 1)
    a = amp[frame] * rng.lognormal(-(sigma**2) / 2, sigma, total) * rng.choice((-1.0, 1.0), total)
    return np.bincount(pos, weights=a, minlength=n_samples)


#: frequency grid on which filter responses are computed, then interpolated (1 Hz spacing)
_COARSE_F = np.fft.rfftfreq(16000, 1.0 / SAMPLE_RATE)
_COARSE_F[0] = 1e-3


@cache
def _responses(tool: ToolProps, obj: ObjectProps, spec: BehaviorSpec, variant: int = 0) -> dict[str, np.ndarray]:
    """Complex responses (microphone included) of each event family on the coarse grid.

    ``variant`` (0 … :data:`N_VARIANTS` - 1) detunes the grains' resonance: which grains ring
    and how they couple to the container differs between recordings.
    """
    f = _COARSE_F
    detune = RESONANCE_DETUNE[variant]
    obj = replace(obj, resonance_hz=obj.resonance_hz * detune, overtone_hz=obj.overtone_hz * detune)
    # microphone: high-pass ~80 Hz, gentle roll-off above ~6 kHz
    mic = (1j * f / 80) / (1 + 1j * f / 80) / (1 + (f / 6500.0) ** 4)
    h_tool = sum(_resonance(f, f0, q) for f0, q in tool.modes)
    container = _resonance(f, *CONTAINER_MODE)
    thud = _resonance(f, 160.0, 1.5)
    w_fric, w_grain, w_tool, w_wall, w_thud = np.multiply(spec.excitation, tool.excitation)
    out = {}
    if obj.is_granular:
        grain = max(obj.grain_mm, 0.3)
        h_comb = 2.0 / (1.0 / max(obj.hardness, 0.02) + 1.0 / tool.hardness)
        fc = 9000.0 * spec.brightness * np.sqrt(h_comb) / np.sqrt(max(grain, 0.5))
        h_obj = _resonance(f, obj.resonance_hz, obj.resonance_q) + 0.25
        if obj.overtone_hz:
            h_obj = h_obj + 0.5 * _resonance(f, obj.overtone_hz, obj.resonance_q)
        couple = 2.5 * tool.loudness * obj.hardness * min(1.0, grain / 4.0) ** 0.7
        heavy = np.sqrt(obj.density) * min(1.0, grain / 5.0)
        # sliding friction: broadband, brighter for fine hard grains
        h_fric = _resonance(f, 2500.0 * grain**-0.35 * (0.6 + 0.4 * h_comb), 0.7)
        h = w_fric * h_fric + w_grain * h_obj + w_tool * couple * h_tool + w_wall * container + w_thud * heavy * thud
        out["contact"] = mic * h / (1.0 + 1j * f / fc)
        # the tool body and the container: poke impacts and scraping the wall
        h = 0.5 * _resonance(f, obj.resonance_hz, obj.resonance_q) + 0.6 * container + tool.loudness * h_tool
        out["body"] = mic * (h + heavy * thud) / (1 + 1j * f / (6000.0 * np.sqrt(h_comb)))
    else:
        if obj.is_liquid:
            h = _resonance(f, obj.resonance_hz, obj.resonance_q) + 0.3 * _resonance(f, 2.7 * obj.resonance_hz, 1.5)
            h = w_grain * h + 0.15 * w_tool * tool.loudness * h_tool + 0.5 * w_wall * container
            out["contact"] = mic * h / (1 + 1j * f / (3000.0 * spec.brightness))
            splash = 0.7 * _resonance(f, obj.resonance_hz, 1.0) + 0.5 * thud
        else:
            splash = 0.0
        out["body"] = mic * (splash + 0.6 * container + tool.loudness * h_tool) / (1 + 1j * f / 4000.0)
    return out


class _ByteBoundedCache:
    """Least-recently-used cache of arrays, bounded by their total size in bytes."""

    def __init__(self, max_bytes: int):
        self.max_bytes, self.items, self.size = max_bytes, OrderedDict(), 0

    def get(self, key, make):
        if key in self.items:
            self.items.move_to_end(key)
            return self.items[key]
        value = make()
        nbytes = sum(v.nbytes for v in value.values())
        while self.items and self.size + nbytes > self.max_bytes:
            _, old = self.items.popitem(last=False)
            self.size -= sum(v.nbytes for v in old.values())
        self.items[key] = value
        self.size += nbytes
        return value


_GRID_CACHE = _ByteBoundedCache(200 * 2**20)


def _grid_responses(
    tool: ToolProps, obj: ObjectProps, spec: BehaviorSpec, nfft: int, variant: int = 0
) -> dict[str, np.ndarray]:
    """:func:`_responses` interpolated onto the bins of an ``nfft``-point real FFT (cached)."""

    def make():
        f = np.fft.rfftfreq(nfft, 1.0 / SAMPLE_RATE)
        return {
            k: (np.interp(f, _COARSE_F, h.real) + 1j * np.interp(f, _COARSE_F, h.imag)).astype(np.complex64)
            for k, h in _responses(tool, obj, spec, variant).items()
        }

    return _GRID_CACHE.get((tool.name, obj.name, spec.name, nfft, variant), make)


_NOISE_LEN = 1 << 21


@lru_cache(maxsize=2)
def _noise_buffer(kind: str) -> np.ndarray:
    """A long stretch of stationary noise (unit rms), drawn once: ``"room"`` is pink noise
    through the microphone, ``"rumble"`` the arm's structure-borne vibration (< ~300 Hz)."""
    rng = np.random.default_rng(20221219 if kind == "room" else 20221220)
    f = np.fft.rfftfreq(_NOISE_LEN, 1.0 / SAMPLE_RATE)
    f[0] = 1e-3
    mic = (1j * f / 80) / (1 + 1j * f / 80) / (1 + (f / 6500.0) ** 4)
    if kind == "room":
        h = mic / np.sqrt(np.maximum(f, 20.0) / 1000.0)
    else:
        h = mic / (1 + (f / 180.0) ** 2) * (1 + 2 * np.abs(_resonance(f, 95.0, 3.0)))
    x = np.fft.irfft(h * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)), _NOISE_LEN)
    return x / x.std()


def _noise_stretch(kind: str, ns: int, rng: np.random.Generator) -> np.ndarray:
    """``ns`` samples of :func:`_noise_buffer` from a random offset."""
    buf = _noise_buffer(kind)
    if ns < _NOISE_LEN:
        start = int(rng.integers(0, _NOISE_LEN - ns))
        return buf[start : start + ns]
    return np.resize(buf, ns)


@lru_cache(maxsize=6)
def _hum_waveforms(ns: int) -> tuple[np.ndarray, np.ndarray]:
    """Servo whine (harmonics of 310 Hz) and 120 Hz mains hum, ``ns`` samples each."""
    t = np.arange(ns) / SAMPLE_RATE
    p = 2 * np.pi * 310.0 * t
    whine = np.sin(p) + 0.5 * np.sin(2 * p + 0.7) + 0.25 * np.sin(3 * p + 1.9) + 0.3 * np.sin(2 * np.pi * 1870.0 * t)
    return whine.astype(np.float32), np.sin(2 * np.pi * 120.0 * t).astype(np.float32)


def audio(
    motion: Motion,
    inter: Interaction,
    joint_velocity: np.ndarray,
    obj: ObjectProps,
    tool: ToolProps,
    spec: BehaviorSpec,
    state: Conditions,
    rng: np.random.Generator,
) -> np.ndarray:
    """Microphone signal (float, [-1, 1]) at 16 kHz of one recording."""
    n = motion.t_nom.shape[0]
    ns = n * SAMPLES_PER_FRAME
    nfft = sfft.next_fast_len(ns + 2048, real=True)  # zero-padded: linear, not circular
    resp = _grid_responses(tool, obj, spec, nfft, int(rng.integers(N_VARIANTS)))
    trains: dict[str, np.ndarray | None] = {}
    width = swept_width(tool, obj.grain_mm if obj.is_granular else 0.0)
    wrist_rate = np.abs(motion.wrist_vel)
    sweep = inter.speed + 1.5 * np.abs(motion.vel[:, 2]) + wrist_rate * tool.twist_radius_m
    if obj.is_granular:
        grain = max(obj.grain_mm, 0.3)
        e = obj.sound_speed_exp
        rel = np.clip(sweep / V_REF, 0, 4)
        rate = (
            K_EVENT_RATE
            * state.activity
            * (width / 0.02)
            * np.clip(inter.depth / 0.03, 0, 2)
            * (1.0 / grain) ** 1.2
            * rel ** (0.8 * e)
        )
        amp = (
            K_EVENT_AMP
            * (0.4 + 0.6 * tool.hardness)
            * catch(tool, grain)
            * grain**0.9
            * np.sqrt(obj.density)
            * obj.hardness**0.7
            * rel ** (0.5 * e)
        )
        trains["contact"] = _train(rate, amp, rng, ns)
    elif obj.is_liquid:
        visc = 1.0 / (1.0 + 3.0 * obj.viscosity)
        rel = np.clip(sweep / V_REF, 0, 5)
        rate = (
            K_LIQUID_RATE
            * state.activity
            * visc
            * (width / 0.02)
            * (inter.depth > 0)
            * rel ** (0.8 * obj.sound_speed_exp)
        )
        amp = K_LIQUID_AMP * obj.density * rel ** (0.5 * obj.sound_speed_exp)
        trains["contact"] = _train(rate, amp, rng, ns, sigma=0.9)
    body = None
    if inter.impact_frames.size:
        body = np.zeros(ns)
        hard = obj.hardness if obj.is_granular else 0.1
        a = (
            K_IMPACT_AMP
            * inter.impact_speed
            * np.sqrt(obj.density)
            * (0.3 + hard)
            * rng.lognormal(0, 0.3, inter.impact_frames.size)
        )
        body[np.minimum(inter.impact_frames * SAMPLES_PER_FRAME, ns - 1)] = a
    # the tool's edge scraping the container wall
    moving = (inter.speed + wrist_rate * tool.twist_radius_m) > 1e-4
    near = 1.0 / (1.0 + np.exp(np.clip(inter.wall_gap / 0.001, -50, 50))) * moving
    if near.max() > 1e-3:
        scrape = _train(K_SCRAPE_RATE * near, K_SCRAPE_AMP * tool.hardness * np.ones(n), rng, ns)
        if scrape is not None:
            body = scrape if body is None else body + scrape
    trains["body"] = body
    spec = None
    for name, tr in trains.items():
        if tr is not None:
            part = sfft.rfft(tr.astype(np.float32), nfft) * resp[name]
            spec = part if spec is None else spec + part
    if spec is None:
        x = np.zeros(ns)
    else:
        f = np.linspace(0.0, SAMPLE_RATE / 2, spec.shape[0])
        eq = np.exp(np.interp(np.log(np.maximum(f, 1.0)), np.log(_EQ_F), state.eq))
        x = sfft.irfft(spec * eq.astype(np.float32), nfft)[:ns].astype(np.float64)
    # room noise, and occasional background sounds (voices, steps, a door) in the lab
    x += (ROOM_NOISE * state.room_noise) * _noise_stretch("room", ns, rng)
    counts = rng.poisson(BACKGROUND_RATE * ns / SAMPLE_RATE)
    for _ in range(counts):
        dur = int(min(ns, SAMPLE_RATE * rng.uniform(0.2, 1.5)))
        at = int(rng.integers(0, ns - dur + 1))
        env = np.sin(np.linspace(0, np.pi, dur)) * BACKGROUND_AMP * rng.lognormal(0, 0.7)
        x[at : at + dur] += env * _noise_stretch("rumble" if rng.random() < 0.3 else "room", dur, rng)
    # servo whine and structure-borne rumble following the joint speed, and mains hum
    jspeed = np.abs(joint_velocity) @ np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.15])
    whine, mains = _hum_waveforms(ns)
    env = np.repeat(HUM_AMP * state.hum_gain * (0.1 + 2.5 * jspeed), SAMPLES_PER_FRAME)
    x += env * (whine + RUMBLE_RATIO * _noise_stretch("rumble", ns, rng))
    x += (0.3 * HUM_AMP * state.hum_gain) * mains
    x *= AUDIO_GAIN * state.audio_gain
    return np.tanh(x)  # the microphone preamp saturates softly
