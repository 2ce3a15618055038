"""KEMA, the paper's baseline (:mod:`tooltransfer.kema`): one kernel manifold alignment per
repeat and modality; conditions ``kema`` (faithful) and ``kema_aligned`` (latent signs aligned
on the shared objects), as ``kema.variants`` selects."""

from __future__ import annotations

from .base import Aligned, Method

#: variant -> condition
VARIANTS = {"faithful": "kema", "aligned": "kema_aligned"}


class KEMA(Method):
    name = "kema"
    label = "KEMA"
    section = "kema"
    section_skip = ("variants",)  # which conditions the classifiers test: not the alignment's

    def conditions(self, params):
        return tuple(VARIANTS[v] for v in VARIANTS if v in params.kema_variants)

    def align(self, problems, *, params, options, context, log):
        from .. import kema as kema_lib  # scipy.linalg: not imported at planning

        log(f"{context['name']}: {len(problems)} KEMA alignments")
        out = {}
        for p in problems:
            a, b, novel_t = p.align_source, p.align_target, p.target_novel
            Z1, Z2, Z2t = kema_lib.kema(
                a.X, a.y, b.X, b.y, novel_t.X, rng=p.seed, sigma_mean=params.kema_sigma_mean, **params.kema
            )
            test = Z2t[p.test_mask]
            signs = kema_lib.sign_alignment(Z1, a.y, Z2, b.y)
            out[p.key] = Aligned(train=Z1[p.source_novel], test={"kema": test, "kema_aligned": test * signs})
        return out, None
