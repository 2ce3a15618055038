"""TL, the paper's method: one triplet-loss encoder pair per repeat and modality, every encoder
of a projection trained together in one stacked model (:mod:`tooltransfer.methods.triplet`)."""

from __future__ import annotations

import numpy as np

from .base import Aligned, Method


def _progress(name, epoch, epochs, losses, entries) -> str:
    """One progress line of a projection's stacked TL training: the loss overall and per repeat."""
    losses = np.asarray(losses, dtype=np.float64)
    repeats = sorted({r for r, _ in entries})
    by_repeat = [float(np.mean([losses[i] for i, (r, _) in enumerate(entries) if r == rr])) for rr in repeats]
    return (
        f"{name} TL epoch {epoch}/{epochs}: mean loss {float(np.mean(losses)):.4f} "
        f"(min {float(np.min(losses)):.4f}, max {float(np.max(losses)):.4f}); by repeat "
        + " ".join(f"{rr + 1}:{v:.4f}" for rr, v in zip(repeats, by_repeat))
    )


class TL(Method):
    name = "tl"
    label = "TL"
    section = "tl"
    section_skip = ("log_every",)  # a job resource: logging reruns nothing
    uses_torch = True

    def align(self, problems, *, params, options, context, log):
        from . import triplet  # torch: not imported at planning

        name, tl = context["name"], params.tl
        keys = [p.key for p in problems]
        epochs = tl.get("epochs", "?")
        n_r, n_m = len({r for r, _ in keys}), len({m for _, m in keys})
        log(f"{name}: training {len(keys)} TL encoders together ({n_r} repeats x {n_m} modalities, {epochs} epochs)")
        enc = triplet.fit_triplet_encoders(
            [p.align_source.X for p in problems],
            [p.align_source.y for p in problems],
            [p.align_target.X for p in problems],
            [p.align_target.y for p in problems],
            [p.seed for p in problems],
            progress=lambda epoch, losses: log(_progress(name, epoch, epochs, losses, keys)),
            **tl,
        )
        log(f"{name}: TL trained on {enc.device} in {enc.dtype}, {enc.update} Adam update")
        log(f"{name}: TL {enc.early_exit_summary()}")
        out = {}
        for i, p in enumerate(problems):
            train = enc.transform(i, p.align_source.X[p.source_novel], "source")
            out[p.key] = Aligned(train=train, test={"tl": enc.transform(i, p.target_test.X, "target")})
        return out, enc.arithmetic()
