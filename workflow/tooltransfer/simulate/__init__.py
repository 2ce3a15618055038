"""Simulated UR5 tool dataset: objects × tools × behaviors -> audio, joint states, wrench.

The project's default data (the real recordings cannot be downloaded everywhere). Latent
object properties (:mod:`.objects`), tool material and geometry (:mod:`.tools`) and behavior
motions (:mod:`.behaviors`) drive a physical-ish signal model (:mod:`.signals`); :mod:`.dataset`
writes recordings in the real dataset's layout and formats.
"""

from importlib import import_module

from tooltransfer.simulate.behaviors import BEHAVIOR_SPECS, duration_s, n_frames
from tooltransfer.simulate.objects import OBJECT_PROPS
from tooltransfer.simulate.tools import TOOL_PROPS

#: loaded on first use: the signal model imports scipy.signal (about a second), which planning
#: a run (the Snakefile reads the behaviors' durations) does not need
_DATASET = ("simulate_recording", "trial_paths", "trial_timestamp", "write_recording", "write_tool")


def __getattr__(name):
    if name in _DATASET:
        return getattr(import_module("tooltransfer.simulate.dataset"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
