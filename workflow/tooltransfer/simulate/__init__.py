"""Simulated UR5 tool dataset: objects × tools × behaviors -> audio, joint states, wrench.

The project's default data (the real recordings cannot be downloaded everywhere). Latent
object properties (:mod:`.objects`), tool material and geometry (:mod:`.tools`) and behavior
motions (:mod:`.behaviors`) drive a physical-ish signal model (:mod:`.signals`); :mod:`.dataset`
writes recordings in the real dataset's layout and formats.
"""

from tooltransfer.simulate.behaviors import BEHAVIOR_SPECS, duration_s, n_frames
from tooltransfer.simulate.dataset import (
    simulate_recording,
    trial_paths,
    trial_timestamp,
    write_recording,
    write_tool,
)
from tooltransfer.simulate.objects import OBJECT_PROPS
from tooltransfer.simulate.tools import TOOL_PROPS

__all__ = [
    "BEHAVIOR_SPECS",
    "OBJECT_PROPS",
    "TOOL_PROPS",
    "duration_s",
    "n_frames",
    "simulate_recording",
    "trial_paths",
    "trial_timestamp",
    "write_recording",
    "write_tool",
]
