"""Material and geometry of the 6 tools held by the UR5's gripper."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ToolProps:
    """One tool: what it sounds like, how much material it sweeps, how it transmits force."""

    name: str
    #: ``"metal"``, ``"plastic"`` or ``"wood"``
    material: str
    #: width of the part that sweeps through the material (m)
    width_m: float
    #: fraction of that width that is solid (a whisk's wire cage or a fork's tines are porous)
    solidity: float
    #: area of the tip that leads into the material when poking (m^2)
    tip_area_m2: float
    #: lever arm of the material's resistance when the tool is twisted about its axis (m)
    twist_radius_m: float
    #: stiffness 0 (floppy) … 1 (rigid): deformable tools low-pass and compress forces
    stiffness: float
    #: time constant of the force low-pass through the tool (s)
    lowpass_s: float
    #: force (N) above which the tool bends and the force saturates
    saturation_n: float
    #: hardness of the tool's surface, 0 … 1 (sharpness of contact sounds)
    hardness: float
    #: how loudly the tool's own body rings when excited, relative
    loudness: float
    #: structural modes ``(frequency Hz, quality factor)`` of the tool body
    modes: tuple[tuple[float, float], ...]
    #: mass (kg) of the tool, read by the wrist force sensor as an offset
    mass_kg: float
    #: gap between tines or wires (m); grains smaller than it flow through a porous tool
    gap_m: float = 0.0
    #: how the tool sits in the gripper: rotation about the sensor axis and tilt from it (rad)
    mount_yaw: float = 0.0
    mount_tilt: float = 0.0
    #: distance from the wrist to the tip (m): the lever of the tip force on the wrist joints
    length_m: float = 0.18
    #: how much lower (+) or higher (-) than nominal the tip reaches (m)
    reach_m: float = 0.0
    #: what the tool makes sound when moved through grains: multiplies a behavior's weights of
    #: sliding friction, grain resonance, the tool's own modes, the container wall, a low thud
    excitation: tuple[float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 1.0)
    #: grain size (mm) the tool's features catch best (blade gap, tine or wire spacing, bowl),
    #: and how much louder and more often such grains click and jam
    catch_mm: float = 3.0
    catch_gain: float = 2.0


TOOL_PROPS: dict[str, ToolProps] = {
    p.name: p
    for p in (
        ToolProps(
            "metal-scissor",
            "metal",
            0.016,
            1.0,
            1.5e-4,
            0.007,
            1.00,
            0.004,
            400.0,
            1.00,
            1.00,
            ((1850.0, 45.0), (4300.0, 60.0), (7100.0, 50.0)),
            0.085,
            mount_yaw=0.3,
            mount_tilt=0.15,
            length_m=0.18,
            reach_m=-0.004,
            excitation=(0.8, 0.6, 1.5, 0.3, 0.5),
            catch_mm=1.5,
            catch_gain=3.0,
        ),
        ToolProps(
            "metal-whisk",
            "metal",
            0.045,
            0.25,
            2.0e-4,
            0.020,
            0.25,
            0.060,
            60.0,
            0.95,
            0.85,
            ((820.0, 70.0), (2650.0, 80.0), (5300.0, 60.0)),
            0.060,
            gap_m=0.008,
            mount_yaw=-0.5,
            mount_tilt=0.3,
            length_m=0.25,
            reach_m=0.005,
            excitation=(0.3, 1.2, 1.2, 0.6, 0.2),
            catch_mm=6.0,
            catch_gain=1.5,
        ),
        ToolProps(
            "plastic-knife",
            "plastic",
            0.020,
            1.0,
            4e-5,
            0.009,
            0.45,
            0.035,
            120.0,
            0.40,
            0.45,
            ((640.0, 6.0), (2100.0, 8.0)),
            0.008,
            mount_yaw=1.2,
            mount_tilt=-0.2,
            length_m=0.17,
            reach_m=0.0,
            excitation=(1.5, 0.3, 0.4, 0.2, 0.3),
            catch_mm=0.7,
            catch_gain=1.5,
        ),
        ToolProps(
            "plastic-spoon",
            "plastic",
            0.034,
            1.0,
            6e-4,
            0.016,
            0.55,
            0.025,
            150.0,
            0.40,
            0.50,
            ((470.0, 5.0), (1700.0, 7.0)),
            0.010,
            mount_yaw=0.0,
            mount_tilt=0.35,
            length_m=0.16,
            reach_m=-0.003,
            excitation=(0.8, 1.0, 0.5, 1.0, 0.8),
            catch_mm=10.0,
            catch_gain=2.0,
        ),
        ToolProps(
            "wooden-chopstick",
            "wood",
            0.007,
            1.0,
            3e-5,
            0.0035,
            0.90,
            0.010,
            300.0,
            0.60,
            0.35,
            ((1500.0, 12.0), (3900.0, 10.0)),
            0.012,
            mount_yaw=-1.0,
            mount_tilt=0.05,
            length_m=0.22,
            reach_m=0.007,
            excitation=(1.0, 0.5, 0.5, 0.3, 0.2),
            catch_mm=4.0,
            catch_gain=2.0,
        ),
        ToolProps(
            "wooden-fork",
            "wood",
            0.028,
            0.6,
            1.2e-4,
            0.014,
            0.80,
            0.015,
            250.0,
            0.60,
            0.45,
            ((900.0, 10.0), (2500.0, 10.0)),
            0.020,
            gap_m=0.004,
            mount_yaw=0.7,
            mount_tilt=-0.3,
            length_m=0.19,
            reach_m=0.0,
            excitation=(0.6, 1.2, 0.8, 0.5, 0.5),
            catch_mm=3.5,
            catch_gain=3.0,
        ),
    )
}


def swept_width(tool: ToolProps, grain_mm: float = 0.0) -> float:
    """Width of material (m) the tool pushes through grains of ``grain_mm`` (0: a liquid).

    Grains smaller than the gaps of a porous tool flow through it; a narrow tool drags along
    the grains it catches at its edges, so it pushes more than its own width of coarse grains.
    """
    if grain_mm <= 0:
        return tool.width_m * tool.solidity
    g = grain_mm / 1000.0
    held = tool.solidity
    if tool.gap_m > 0:
        held += (1.0 - tool.solidity) / (1.0 + np.exp(-(g - tool.gap_m) / (0.25 * tool.gap_m)))
    return tool.width_m * held + 0.5 * g


def catch(tool: ToolProps, grain_mm: float) -> float:
    """Relative loudness and jamming of grains of ``grain_mm`` with this tool (1 far from
    its :attr:`~ToolProps.catch_mm`, up to 1 + ``catch_gain`` at it; a log-normal bump)."""
    if grain_mm <= 0:
        return 1.0
    return 1.0 + tool.catch_gain * float(np.exp(-0.5 * (np.log(grain_mm / tool.catch_mm) / 0.5) ** 2))
