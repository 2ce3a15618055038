"""The interface every transfer method meets: what the protocol hands it, what it returns.

A method maps a source and a target context into one space from their alignment rows. For
each repeat and modality of a projection the protocol hands it a :class:`Problem`; the method
returns an :class:`Aligned`: the latent rows of the source's novel objects (which train the
transfer classifier) and of the target's test rows (which test it), per condition it produces.
A method knows nothing of files, Snakemake or the tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the attributes a method declares (checked when it is loaded)
REQUIRED = ("name", "label", "conditions", "align")


@dataclass(frozen=True)
class RowSet:
    """Rows of one context: ``X`` (n, D), ``y`` object ids, ``trial`` numbers."""

    X: np.ndarray
    y: np.ndarray
    trial: np.ndarray


@dataclass(frozen=True)
class Problem:
    """One repeat and modality of a projection, in input space.

    ``align_source`` / ``align_target``: the alignment rows (``X``, ``y`` object ids,
    ``trial``; augmented rows have trial -1); ``source_novel``: the mask of ``align_source``
    rows of the novel objects (their latent rows train the classifier); ``target_test``: the
    target rows to project for testing; ``target_novel`` and ``test_mask``: every target row of
    the novel objects and which of them are ``target_test`` (in order), for methods that
    project the novel rows together. ``seed``: this problem's seed; ``key``: (repeat, modality).
    """

    key: tuple
    align_source: object
    align_target: object
    source_novel: np.ndarray
    target_test: object
    target_novel: object
    test_mask: np.ndarray
    seed: int


@dataclass
class Aligned:
    """A method's answer to one :class:`Problem`: ``train`` the latent rows of
    ``align_source[source_novel]`` (in order); ``test`` per condition the latent rows of
    ``target_test`` (in order), all of one width."""

    train: np.ndarray
    test: dict


class Method:
    """Base of a transfer method: a ``name`` (its condition in the tables), a ``label`` (how the
    tables print it), its ``defaults`` (config ``method_params.<name>`` overrides them), the
    ``conditions`` it produces, and :meth:`align`; a shipped method may read a config
    ``section`` of its own."""

    name = ""
    label = ""
    defaults: dict = {}
    #: the config section holding the method's options (TL: ``tl``), if any, and the keys of it
    #: its alignment does not read (logging, classification-time choices)
    section: str | None = None
    section_skip: tuple = ()
    #: the keys of its section the classification reads (KEMA: which variants are tested)
    section_classify: tuple = ()
    #: computes with torch: its alignment jobs request the configured GPUs and limit torch's
    #: threads; the jobs of a method without it do not import torch
    uses_torch = False

    def check_config(self, config: dict) -> None:
        """Refuse, in one line (ValueError naming the key), a config this method cannot run
        under; called at planning for each configured method (by default, nothing to check)."""

    def conditions(self, params) -> tuple[str, ...]:
        """The classifier conditions this method produces (one classifier, trained on its
        ``train`` rows, is tested on each); by default one, named after the method."""
        return (self.name,)

    def align(self, problems: list[Problem], *, params, options: dict, context: dict, log) -> tuple[dict, dict | None]:
        """Every problem of one projection: ``({key: Aligned}, record)``; ``record`` (or None)
        says where and how it computed (TL: device and precision). ``options``: the method's
        defaults with the config's ``method_params`` over them; ``context``: ``source``,
        ``target``, ``name`` (the projection, for log lines)."""
        raise NotImplementedError


class RowMethod(Method):
    """A method that aligns each problem on its own from the rows: :meth:`fit` returns the two
    maps; the source's novel rows and the target's test rows go through them."""

    def fit(self, Xs, ys, Xt, yt, *, rng, **options):
        """``(map_source, map_target)``: functions from input rows to latent rows."""
        raise NotImplementedError

    def align(self, problems, *, params, options, context, log):
        out = {}
        log(f"{context['name']}: {len(problems)} {self.label} alignments")
        for p in problems:
            a, b = p.align_source, p.align_target
            fs, ft = self.fit(a.X, a.y, b.X, b.y, rng=np.random.default_rng(p.seed), **options)
            out[p.key] = Aligned(train=fs(a.X[p.source_novel]), test={self.name: ft(p.target_test.X)})
        return out, None
