"""Latent physical properties of the 15 objects (granular materials, liquids, empty container).

Values are plausible magnitudes, not measurements: they drive the simulator's audio
(contact events), effort and force (resistance of the material to the tool).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ObjectProps:
    """One object in its cylindrical container.

    ``kind`` is ``"granular"``, ``"liquid"`` or ``"none"`` (the empty container).
    """

    name: str
    kind: str
    #: typical grain size (mm); 0 for liquids and the empty container
    grain_mm: float
    #: bulk density (g/cm^3)
    density: float
    #: hardness of a grain, 0 (foam) … 1 (steel)
    hardness: float
    #: internal friction coefficient of the bulk (granular shear resistance)
    friction: float
    #: dynamic viscosity (Pa·s); 0 for granular materials
    viscosity: float
    #: resonance frequency (Hz) and quality factor of a grain (liquids: of bubbles/slosh)
    resonance_hz: float
    resonance_q: float
    #: nominal fill level as a fraction of the container height
    fill: float
    #: how rounded/slippery grains are, 0 (angular, interlocking) … 1 (spheres)
    roundness: float = 0.5
    #: second, higher resonance of hard grains (Hz), 0 for none
    overtone_hz: float = 0.0
    #: how much granular drag rises with speed (0 = pure Coulomb friction)
    rate_sensitivity: float = 0.8
    #: upward push on the tool relative to the horizontal drag
    lift: float = 0.25
    #: relative change of resistance over a recording as the bulk compacts (+) or loosens (-)
    consolidation: float = 0.0
    #: how steeply contact sounds grow with the tool's speed (power ~ speed^(1.8 x this))
    sound_speed_exp: float = 1.0

    @property
    def is_granular(self) -> bool:
        return self.kind == "granular"

    @property
    def is_liquid(self) -> bool:
        return self.kind == "liquid"


def _g(
    name,
    grain,
    density,
    hardness,
    friction,
    res,
    q,
    fill=0.6,
    roundness=0.5,
    overtone=0.0,
    rate=0.8,
    lift=0.25,
    consolidation=0.0,
    sound=1.0,
):
    return ObjectProps(
        name,
        "granular",
        grain,
        density,
        hardness,
        friction,
        0.0,
        res,
        q,
        fill,
        roundness,
        overtone,
        rate,
        lift,
        consolidation,
        sound,
    )


OBJECT_PROPS: dict[str, ObjectProps] = {
    p.name: p
    for p in (
        _g(
            "cane-sugar",
            0.8,
            0.85,
            0.70,
            0.65,
            5200.0,
            2.5,
            fill=0.60,
            roundness=0.30,
            rate=0.3,
            lift=0.35,
            consolidation=0.3,
            sound=1.6,
        ),
        _g(
            "chia-seed",
            1.8,
            0.68,
            0.35,
            0.40,
            3600.0,
            2.0,
            fill=0.55,
            roundness=0.75,
            rate=1.2,
            lift=0.15,
            consolidation=0.1,
            sound=1.2,
        ),
        _g(
            "chickpea",
            9.0,
            0.76,
            0.60,
            0.50,
            1900.0,
            4.0,
            fill=0.62,
            roundness=0.80,
            rate=0.7,
            lift=0.25,
            consolidation=-0.1,
            sound=0.6,
        ),
        ObjectProps("detergent", "liquid", 0.0, 1.05, 0.0, 0.0, 1.5, 380.0, 1.2, 0.55, sound_speed_exp=1.2),
        ObjectProps("empty", "none", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        _g(
            "glass-bead",
            6.0,
            1.55,
            0.95,
            0.30,
            4700.0,
            28.0,
            fill=0.55,
            roundness=0.95,
            overtone=9800.0,
            rate=1.3,
            lift=0.1,
            consolidation=-0.2,
            sound=0.9,
        ),
        _g(
            "kidney-bean",
            14.0,
            0.78,
            0.55,
            0.55,
            1400.0,
            4.0,
            fill=0.65,
            roundness=0.55,
            rate=0.6,
            lift=0.3,
            consolidation=-0.05,
            sound=0.55,
        ),
        _g(
            "metal-nut-bolt",
            12.0,
            2.60,
            1.00,
            0.75,
            3300.0,
            35.0,
            fill=0.55,
            roundness=0.15,
            overtone=7100.0,
            rate=0.5,
            lift=0.5,
            consolidation=0.0,
            sound=0.5,
        ),
        _g(
            "plastic-bead",
            8.0,
            0.62,
            0.60,
            0.35,
            2600.0,
            9.0,
            fill=0.58,
            roundness=0.90,
            rate=1.1,
            lift=0.1,
            consolidation=-0.2,
            sound=1.0,
        ),
        _g(
            "salt",
            0.45,
            1.25,
            0.75,
            0.70,
            6400.0,
            2.0,
            fill=0.55,
            roundness=0.25,
            rate=0.3,
            lift=0.3,
            consolidation=0.4,
            sound=1.7,
        ),
        _g(
            "split-green-pea",
            5.0,
            0.80,
            0.55,
            0.55,
            2500.0,
            3.0,
            fill=0.60,
            roundness=0.45,
            rate=0.8,
            lift=0.35,
            consolidation=0.05,
            sound=1.0,
        ),
        _g(
            "styrofoam-bead",
            4.0,
            0.03,
            0.05,
            0.40,
            900.0,
            1.5,
            fill=0.70,
            roundness=0.90,
            rate=1.6,
            lift=0.5,
            consolidation=-0.3,
            sound=1.4,
        ),
        ObjectProps("water", "liquid", 0.0, 1.00, 0.0, 0.0, 0.001, 950.0, 2.0, 0.60, sound_speed_exp=2.2),
        _g(
            "wheat",
            5.5,
            0.78,
            0.50,
            0.55,
            3000.0,
            3.0,
            fill=0.60,
            roundness=0.40,
            rate=0.8,
            lift=0.4,
            consolidation=-0.1,
            sound=1.1,
        ),
        _g(
            "wooden-button",
            15.0,
            0.50,
            0.55,
            0.60,
            1250.0,
            6.0,
            fill=0.55,
            roundness=0.20,
            rate=0.9,
            lift=0.6,
            consolidation=0.15,
            sound=0.7,
        ),
    )
}
