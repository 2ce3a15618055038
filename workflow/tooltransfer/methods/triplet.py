"""Triplet-loss (TL) knowledge transfer: an MLP encoder maps source and target features into a
shared latent space where rows of the same object lie closer than rows of different objects.

Many independent encoder trainings (e.g. every repeat × modality of a projection) train together
as one stacked model (:mod:`tooltransfer.methods.stacked`); entry ``e`` of a call is exactly the training
it would be alone: its own seed gives its initial weights, triplets and batch order.

Exact early exit (``early_exit="exact"``, triplet set drawn once): an entry whose every triplet
had a strictly negative hinge in every batch of an epoch got exactly zero gradients in it; if
Adam's remaining zero-gradient moves were provably below half a float32 spacing of each of its
parameters at the start of that epoch (:func:`tooltransfer.methods.stacked.adam_drift_ulps`), the
parameters did not change during the epoch and cannot change later: the same triplets meet the
same weights in every remaining epoch, so every remaining step repeats the same arithmetic. Such
an entry is *frozen*; once all entries are, training stops, and the exported weights, latent
features and losses are bitwise those of the full training. The one property of the kernels this
relies on, that a row's latent does not depend on the other rows of its batch or its position in
it (every batch has one shape, :func:`epoch_batches`, so no shape-specific kernel path enters), is
checked at the first freeze (the exit is switched off where it fails), and a frozen entry
that shows a non-negative hinge again also switches it off.

A frozen entry also leaves the stack at the end of the epoch it froze in: the others go on in
a smaller stack (:meth:`tooltransfer.methods.stacked.StackedMLP.select`), its weights are exported as
they are (bitwise those it would end with). That relies on a second property, that an entry's
arithmetic does not depend on the other entries of its stack: the batched matrix products
compute each entry alone, and Adam's update is elementwise with no parameter in its kernel's
scalar remainder (:data:`FLAT_ALIGN`). It is checked at every such step on one batch (latents
and gradients of the remaining entries bitwise equal in both stacks; rows independent of their
batch in the smaller one); where it fails, frozen entries stay in the stack to its end. An
entry that left is no longer watched for a non-negative hinge (the first check stays). An
``epoch_end`` hook watches every entry every epoch, so its stack keeps them all.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from ..device import select_device, select_precision
from ..standardize import standardizer
from .stacked import FLAT_ALIGN, StackedMLP, init_mlp, mlp_apply, mlp_params, resolve_update

STANDARDIZE = ("pooled", "per_context", "none")
#: how a positive / negative is drawn: rows (uniform over the rows of both contexts) | contexts
#: (a context first, each with probability 1/2 where both hold a candidate, then a row of it)
PAIR_DRAWS = ("rows", "contexts")
EARLY_EXIT = ("never", "exact")
#: the two sides of a projection, each with its own input layer and standardisation
SIDES = ("source", "target")
#: ``torch.nn.functional.pairwise_distance``'s default eps, added to the difference
PAIRWISE_EPS = 1e-6


def draw_triplets(y_source, y_target, rng: np.random.Generator, pair_draw: str = "rows"):
    """One triplet per source row, as index arrays into the stacked rows ``[source; target]``.

    Anchor ``i`` is source row ``i``; its positive is a random *other* row of the same object and
    its negative a random row of a different object, both from either context: ``pair_draw``
    ``rows``, uniformly over the rows of both contexts (a context is picked in proportion to its
    candidate rows); ``contexts``, the source or the target with probability 1/2 each (the
    source alone where the target holds no candidate, e.g. a novel object's positive), then a
    uniform row of that context. Returns ``(anchor, positive, negative)`` int arrays of length
    ``len(y_source)``.
    """
    if pair_draw not in PAIR_DRAWS:
        raise ValueError(f"tl.pair_draw: {pair_draw!r} is not one of {', '.join(PAIR_DRAWS)}")
    if pair_draw == "contexts":
        return _draw_by_context(y_source, y_target, rng)
    y_s, y_t = np.asarray(y_source), np.asarray(y_target)
    if y_s.ndim != 1 or y_t.ndim != 1 or len(y_s) == 0:
        raise ValueError("y_source/y_target: need non-empty 1-D label arrays")
    y = np.concatenate([y_s, y_t])
    n_s, n = len(y_s), len(y)
    _, inv, counts = np.unique(y, return_inverse=True, return_counts=True)
    order = np.argsort(inv, kind="stable")  # rows grouped by class
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pos = np.empty(n, dtype=np.int64)  # position of each row within its class block
    pos[order] = np.arange(n) - start[inv[order]]
    c = inv[:n_s]
    cnt = counts[c]
    if np.any(cnt < 2):
        bad = y_s[np.argmax(cnt < 2)]
        raise ValueError(f"y_source: object {bad!r} has a single row, so it has no positive")
    if np.any(cnt == n):
        raise ValueError("y_source/y_target: a single object, so there is no negative")
    r = rng.integers(0, cnt - 1)  # among the cnt - 1 other rows of the anchor's object
    r = r + (r >= pos[:n_s])
    positive = order[start[c] + r]
    q = rng.integers(0, n - cnt)  # among the rows of every other object
    q = q + cnt * (q >= start[c])
    negative = order[q]
    return np.arange(n_s), positive, negative


def _pick(y, classes, rng, same: bool, exclude=None) -> np.ndarray:
    """Per entry of ``classes``, a uniformly random index into ``y`` of that class (``same``) or of
    another class, never ``exclude[k]``; -1 where there is none."""
    y = np.asarray(y)
    out = np.full(len(classes), -1, dtype=np.int64)
    for k, c in enumerate(classes):
        cand = np.flatnonzero((y == c) == same)
        if exclude is not None:
            cand = cand[cand != exclude[k]]
        if len(cand):
            out[k] = cand[rng.integers(len(cand))]
    return out


def _draw_by_context(y_source, y_target, rng):
    """:func:`draw_triplets` with ``pair_draw="contexts"``."""
    y_s, y_t = np.asarray(y_source), np.asarray(y_target)
    if y_s.ndim != 1 or y_t.ndim != 1 or len(y_s) == 0:
        raise ValueError("y_source/y_target: need non-empty 1-D label arrays")
    n_s = len(y_s)
    anchors = np.arange(n_s)
    picked = []
    for same in (True, False):
        from_s = _pick(y_s, y_s, rng, same, exclude=anchors if same else None)
        from_t = _pick(y_t, y_s, rng, same)
        take_t = rng.random(n_s) < 0.5
        take_t = (take_t & (from_t >= 0)) | (from_s < 0)
        choice = np.where(take_t, n_s + from_t, from_s)
        if np.any(choice < 0) or np.any(take_t & (from_t < 0)):
            what = "a single row, so it has no positive" if same else "no other object, so there is no negative"
            raise ValueError(f"y_source/y_target: object {y_s[int(np.argmax(choice < 0))]!r} has {what}")
        picked.append(choice)
    return anchors, picked[0], picked[1]


def triplet_schedule(
    y_source, y_target, seed: int, epochs: int, *, redraw_each_epoch: bool = False, pair_draw: str = "rows"
):
    """Yield, per epoch, the ``(n_source, 3)`` triplets (A, P, N) in that epoch's batch order.

    The triplet set is drawn once (or every epoch with ``redraw_each_epoch``; positives and
    negatives as ``pair_draw`` says, :func:`draw_triplets`), then each epoch takes a fresh
    permutation; everything comes from ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    triplets = np.stack(draw_triplets(y_source, y_target, rng, pair_draw), axis=1)
    for epoch in range(epochs):
        if redraw_each_epoch and epoch > 0:
            triplets = np.stack(draw_triplets(y_source, y_target, rng, pair_draw), axis=1)
        yield triplets[rng.permutation(len(triplets))]


@dataclass
class TripletEncoders:
    """Trained TL encoders; entry ``e`` of the training call is ``transform(e, ...)``."""

    layers: list  # per entry: {"source": [(W (in, out), b)], "target": [...]} float32
    stats: list  # per entry: {"source": (mean, std), "target": (mean, std)} float64
    final_loss: np.ndarray  # per entry: mean batch loss of the last epoch
    history: list = field(default_factory=list)  # [(epoch, per-entry mean loss)]
    device: str = "cpu"
    dtype: str = "float32"
    update: str = "eager"  # how Adam's step ran: eager | compiled
    frozen_after: np.ndarray | None = None  # per entry: epoch after which it was frozen (0: never)
    epochs: int = 0  # epochs asked for
    epochs_run: int = 0  # epochs the stack actually trained
    #: per entry: fraction of its triplets whose hinge was not negative in the last epoch trained
    #: (None where neither the early exit nor an epoch_end hook watched the hinges)
    active_fraction: np.ndarray | None = None
    early_exit: str = "never"  # never | exact | "switched off: <why>"
    #: encoder-epochs trained (entries frozen under the exact exit leave the stack, so it is less
    #: than len(self) * epochs_run where they froze at different epochs)
    encoder_epochs_run: int = 0
    compaction: str = ""  # whether frozen encoders left the stack (and why not)

    def arithmetic(self) -> dict:
        """Where and how the encoders trained: ``device``, ``precision`` (fp32 | bf16), ``update``."""
        precision = {"float32": "fp32", "bfloat16": "bf16"}.get(str(self.dtype).removeprefix("torch."), str(self.dtype))
        return {"device": str(self.device), "precision": precision, "update": self.update}

    def __len__(self) -> int:
        return len(self.layers)

    def early_exit_summary(self) -> str:
        """One line: after which epoch each entry froze and how many epochs the stack skipped."""
        if self.early_exit != "exact":
            return f"early exit {self.early_exit}; trained all {self.epochs} epochs"
        f = np.asarray(self.frozen_after)
        skipped = self.epochs - self.epochs_run
        return (
            f"early exit exact: {int(np.sum(f > 0))}/{len(f)} encoders frozen, after epochs "
            + " ".join(str(int(v)) if v else "-" for v in f)
            + f"; trained {self.epochs_run} of {self.epochs} epochs, {skipped} skipped for each "
            f"encoder ({skipped * len(f)} encoder-epochs); {self.compaction}: "
            f"{self.encoder_epochs_run} of {self.epochs * len(f)} encoder-epochs trained"
        )

    def transform(self, e: int, X, side: str = "source") -> np.ndarray:
        """Latent features (float64) of rows ``X`` of ``side`` ("source" | "target") under entry ``e``."""
        if not 0 <= e < len(self.layers):
            raise IndexError(f"e: entry {e} not in 0..{len(self.layers) - 1}")
        if side not in SIDES:
            raise ValueError(f"side: {side!r} is neither 'source' nor 'target'")
        mean, std = self.stats[e][side]
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(mean):
            raise ValueError(f"X: expected (n, {len(mean)}) features for entry {e}, got shape {X.shape}")
        return mlp_apply(self.layers[e][side], (X - mean) / std)


def _standardization(Xs, Xt, how):
    if how == "pooled":
        s = standardizer(np.vstack([Xs, Xt]))
        return {"source": s, "target": s}
    if how == "per_context":
        return {"source": standardizer(Xs), "target": standardizer(Xt)}
    ident = (np.zeros(Xs.shape[1]), np.ones(Xs.shape[1]))
    return {"source": ident, "target": ident}


def _check_inputs(X_source, y_source, X_target, y_target, seeds):
    E = len(seeds)
    if E == 0:
        raise ValueError("seeds: no encoder to train")
    for name, v in (("X_source", X_source), ("y_source", y_source), ("X_target", X_target), ("y_target", y_target)):
        if len(v) != E:
            raise ValueError(f"{name}: {len(v)} entries for {E} seeds")
    Xs = [np.asarray(x, dtype=np.float64) for x in X_source]
    Xt = [np.asarray(x, dtype=np.float64) for x in X_target]
    ys = [np.asarray(y) for y in y_source]
    yt = [np.asarray(y) for y in y_target]
    for e in range(E):
        if Xs[e].ndim != 2 or Xt[e].ndim != 2:
            raise ValueError(f"X_source/X_target[{e}]: need 2-D (rows, features) arrays")
        if Xs[e].shape[1] != Xt[e].shape[1]:
            raise ValueError(f"X_target[{e}]: {Xt[e].shape[1]} features, X_source[{e}] has {Xs[e].shape[1]}")
        if len(ys[e]) != len(Xs[e]) or len(yt[e]) != len(Xt[e]):
            raise ValueError(f"y_source/y_target[{e}]: label count differs from the rows of X")
        if not (np.isfinite(Xs[e]).all() and np.isfinite(Xt[e]).all()):
            raise ValueError(f"X_source/X_target[{e}]: non-finite values")
        if (len(Xs[e]), len(Xt[e])) != (len(Xs[0]), len(Xt[0])):
            raise ValueError(
                f"X_source/X_target[{e}]: {len(Xs[e])}/{len(Xt[e])} rows, entry 0 has "
                f"{len(Xs[0])}/{len(Xt[0])}; one call trains equal-sized alignment sets"
            )
    return Xs, ys, Xt, yt


def triplet_loss_and_grad(z: torch.Tensor, b: int, margin: float, n_valid: int | None = None):
    """Per-entry mean triplet margin loss of latents ``z`` (K, 3b, L) = [A; P; N], d(loss)/dz and
    per entry the number of triplets whose hinge is not strictly negative (those get gradient).

    Same as ``torch.nn.TripletMarginLoss(margin)`` (Euclidean, eps 1e-6 inside the distance) over
    the first ``n_valid`` triplets (default all ``b``); the others are padding: they enter neither
    the loss, its mean, the gradient (exactly zero rows) nor the count.
    """
    n_valid = b if n_valid is None else n_valid
    a, p, n = z[:, :b], z[:, b : 2 * b], z[:, 2 * b :]
    dp = a - p + PAIRWISE_EPS
    dn = a - n + PAIRWISE_EPS
    d_ap = torch.linalg.vector_norm(dp, dim=-1, keepdim=True)
    d_an = torch.linalg.vector_norm(dn, dim=-1, keepdim=True)
    hinge = (d_ap - d_an + margin)[:, :n_valid]
    loss = hinge.clamp_min(0).mean(dim=1).squeeze(-1)
    c = torch.zeros_like(d_ap)
    c[:, :n_valid] = (hinge >= 0).to(z.dtype).div_(n_valid)  # clamp_min passes the gradient at 0, as torch does
    tiny = torch.finfo(z.dtype).tiny
    up = dp.div_(d_ap.clamp_min(tiny)).mul_(c)
    un = dn.div_(d_an.clamp_min(tiny)).mul_(c)
    grad = torch.cat([up - un, -up, un], dim=1)
    return loss, grad, (~(hinge < 0)).sum(dim=(1, 2))


def epoch_batches(n: int, batch_size: int):
    """An epoch's batches of ``n`` triplets, all of one shape: ``(positions, n_valid)`` per batch.

    Every batch holds ``min(batch_size, n)`` triplets; the last one, where ``n`` is not a multiple,
    takes its ``n_valid`` remaining triplets and is completed with the epoch's first ones as
    padding (masked in :func:`triplet_loss_and_grad`), so that no row's latent depends on a
    batch shape that occurs only once per epoch.
    """
    b = min(batch_size, n)
    out = []
    for start in range(0, n, b):
        stop = min(start + b, n)
        out.append((np.r_[start:stop, 0 : b - (stop - start)], stop - start))
    return out


def fit_triplet_encoders(
    X_source,
    y_source,
    X_target,
    y_target,
    seeds,
    *,
    hidden=(1000, 500, 250),
    latent_dim: int = 125,
    margin: float = 1.0,
    lr: float = 1e-4,
    epochs: int = 500,
    batch_size: int = 32,
    redraw_each_epoch: bool = False,
    pair_draw: str = "rows",
    per_context: bool = False,
    standardize: str = "per_context",
    device: str = "auto",
    precision: str = "auto",
    update: str = "auto",
    early_exit: str = "never",
    progress=None,
    log_every: int = 50,
    epoch_end=None,
) -> TripletEncoders:
    """Train one TL encoder per entry (lists indexed alike), all together; see the module doc.

    Entry ``e``: source rows ``X_source[e]`` (labels ``y_source[e]``) and target alignment rows
    ``X_target[e]``; every entry has the same row counts, input widths may differ. The encoder is
    ``D -> hidden... -> latent_dim`` (ReLU between), one shared by both contexts or, with
    ``per_context``, one per context (each row goes through its own context's encoder).
    Triplets from :func:`triplet_schedule` (``pair_draw``); mini-batches of ``batch_size``
    triplets, all of one shape (:func:`epoch_batches`: the last partial batch kept, padded with
    masked triplets); Adam; inputs standardised ``pooled`` | ``per_context`` | ``none``. ``update``:
    Adam's step ``eager`` | ``compiled`` | ``auto`` (:func:`tooltransfer.methods.stacked.resolve_update`).
    ``early_exit``: ``never`` | ``exact`` (module doc; no effect with ``redraw_each_epoch``).
    ``progress(epoch, losses)`` is called every ``log_every`` epochs and after the last epoch
    trained with each entry's mean batch loss of that epoch. ``epoch_end(epoch, stats)``, if
    given, is called after every epoch trained with per-entry arrays: ``active_fraction``
    (triplets whose hinge was not negative), ``drift_ulps`` (the fixed-point bound, < 0.5 when
    the parameters can no longer change; inf unless every hinge of the epoch was negative),
    ``changed`` (float32 parameters that changed in the epoch), ``max_change_ulps`` (the largest
    change, in float32 spacings at the parameter) and ``frozen``.
    """
    if standardize not in STANDARDIZE:
        raise ValueError(f"standardize: {standardize!r} is not one of {', '.join(STANDARDIZE)}")
    if early_exit not in EARLY_EXIT:
        raise ValueError(f"early_exit: {early_exit!r} is not one of {', '.join(EARLY_EXIT)}")
    if epochs < 1 or batch_size < 1 or log_every < 1:
        raise ValueError("epochs, batch_size and log_every must be positive")
    Xs, ys, Xt, yt = _check_inputs(X_source, y_source, X_target, y_target, seeds)
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    E = len(seeds)
    n_s, n_t = len(Xs[0]), len(Xt[0])
    D = [x.shape[1] for x in Xs]
    D_max = max(D)

    stats = [_standardization(Xs[e], Xt[e], standardize) for e in range(E)]
    X_all = np.zeros((E, n_s + n_t, D_max), dtype=np.float32)
    for e in range(E):
        (ms, ss), (mt, st) = stats[e]["source"], stats[e]["target"]
        X_all[e, :n_s, : D[e]] = (Xs[e] - ms) / ss
        X_all[e, n_s:, : D[e]] = (Xt[e] - mt) / st
    X_dev = torch.from_numpy(X_all).to(device=dev, dtype=dtype)

    layers_src, layers_tgt = [], []
    for e, seed in enumerate(seeds):
        gen = torch.Generator().manual_seed(int(seed))
        dims = [D[e], *hidden, latent_dim]
        layers_src.append(init_mlp(gen, dims))
        if per_context:
            layers_tgt.append(init_mlp(gen, dims))
    n_entries = len(layers_src) + len(layers_tgt)
    batches = epoch_batches(n_s, batch_size)
    steps = len(batches)
    n_updates = n_entries * epochs * steps * mlp_params([D[0], *hidden, latent_dim])
    first = StackedMLP(
        layers_src + layers_tgt,
        lr=lr,
        device=dev,
        dtype=dtype,
        update=resolve_update(update, dev.type, dtype, n_updates),
        flat_align=FLAT_ALIGN,
    )

    schedules = [
        triplet_schedule(ys[e], yt[e], seeds[e], epochs, redraw_each_epoch=redraw_each_epoch, pair_draw=pair_draw)
        for e in range(E)
    ]
    # the stack alone holds the model: a stack left behind is freed with its buffers
    stack = _Stack(first, X_dev, np.arange(E), per_context, n_s)
    del first

    exit_mode = early_exit
    if exit_mode == "exact" and redraw_each_epoch:
        exit_mode = "switched off: the triplets are redrawn every epoch"
    watch = exit_mode == "exact" or epoch_end is not None
    # an epoch_end hook measures every entry in every epoch: its stack keeps them all
    compact = exit_mode == "exact" and epoch_end is None
    compaction = "frozen encoders leave the stack" if compact else "every encoder trains to the stack's end"
    freeze = _FreezeTracker(E, per_context)
    left = {}  # entry -> its exported layers, for the entries that left the stack frozen
    history, last, epochs_run, encoder_epochs = [], None, epochs, 0
    with torch.no_grad():
        for epoch in range(1, epochs + 1):
            live = stack.live
            T = torch.from_numpy(np.stack([next(schedules[e]) for e in live])).to(dev)  # (E', n_s, 3)
            loss_live = torch.zeros(len(live), device=dev)
            active_live = torch.zeros(len(live), dtype=torch.int64, device=dev)
            before = stack.model.P.clone() if epoch_end is not None else None
            n_batches = 0
            for positions, n_valid in batches:
                t = T[:, positions]
                loss, n_active = stack.train_batch(t, margin, n_valid)
                loss_live += loss
                if watch:
                    active_live += n_active
                n_batches += 1
            encoder_epochs += len(live)
            # entries that left the stack frozen: every hinge negative, so loss 0 and none active
            loss_sum = torch.zeros(E, device=dev)
            loss_sum[torch.from_numpy(live).to(dev)] = loss_live
            active = np.zeros(E, dtype=np.int64)
            active[live] = active_live.cpu().numpy()
            stop = False
            if exit_mode == "exact" or epoch_end is not None:
                remaining = (epochs - epoch) * steps
                exit_mode = freeze.end_epoch(
                    epoch,
                    stack,
                    active,
                    remaining,
                    exit_mode,
                    lambda T=T, stack=stack: _rows_independent(stack.latents, T, batches),
                    exact_drift=epoch_end is not None,
                )
                if epoch_end is not None:
                    epoch_end(
                        epoch,
                        {
                            "active_fraction": active / n_s,
                            "drift_ulps": freeze.drift.copy(),
                            **freeze.changes(stack.model, before),
                            "frozen": freeze.frozen_after > 0,
                        },
                    )
                stop = exit_mode == "exact" and bool(np.all(freeze.frozen_after > 0)) and epoch < epochs
            logged = epoch % log_every == 0 or epoch == epochs
            if logged or stop:
                last = (loss_sum / n_batches).cpu().numpy().astype(np.float64)
                if logged:
                    history.append((epoch, last))
                if progress is not None:
                    progress(epoch, last)
            if stop:
                # every remaining epoch repeats this one: all hinges negative, so every loss is 0
                epochs_run = epoch
                last = np.zeros(E)
                history += [(e, last.copy()) for e in range(epoch + 1, epochs + 1) if e % log_every == 0 or e == epochs]
                break
            if compact and exit_mode == "exact" and epoch < epochs:
                keep = live[freeze.frozen_after[live] == 0]
                if len(keep) < len(live):
                    smaller, why = stack.without_frozen(keep, T, batches, margin)
                    if smaller is None:
                        compact = False
                        compaction = f"frozen encoders kept in the stack: {why}"
                    else:
                        left.update(stack.exported(np.setdiff1d(live, keep)))
                        stack = smaller

    left.update(stack.exported(stack.live))
    layers = [left[e] for e in range(E)]
    return TripletEncoders(
        layers=layers,
        stats=stats,
        final_loss=last,
        history=history,
        device=str(dev),
        dtype=str(dtype).removeprefix("torch."),
        update=stack.model.update,
        frozen_after=freeze.frozen_after.copy(),
        epochs=epochs,
        epochs_run=epochs_run,
        early_exit=exit_mode,
        encoder_epochs_run=encoder_epochs,
        compaction=compaction,
        active_fraction=active / n_s if watch else None,
    )


class _Stack:
    """The entries of a TL training still in its stacked model: their global indices ``live``
    (ascending), the model (with ``per_context``, ``live``'s source encoders then their target
    encoders) and their rows ``X`` (E', rows, D_max)."""

    def __init__(self, model: StackedMLP, X: torch.Tensor, live: np.ndarray, per_context: bool, n_s: int):
        self.model, self.X, self.live, self.per_context, self.n_s = model, X, np.asarray(live), per_context, n_s
        self.rows = torch.arange(len(live), device=X.device)[:, None]

    def members(self, positions) -> list[int]:
        """The model's entries of the stack's entries at ``positions``."""
        positions = [int(k) for k in positions]
        return positions + ([k + len(self.live) for k in positions] if self.per_context else [])

    def latents(self, t):
        """The training's forward pass of triplets ``t`` (E', b, 3): (z, cache, is_target)."""
        E, b = len(self.live), t.shape[1]
        idx = t.transpose(1, 2).reshape(E, 3 * b)  # [anchors, positives, negatives]
        x = self.X[self.rows, idx]
        if self.per_context:
            x = torch.cat([x, x], dim=0)
        z, cache = self.model.forward(x)
        is_t = None
        if self.per_context:
            is_t = (idx >= self.n_s).unsqueeze(-1)
            z = torch.where(is_t, z[E:], z[:E])
        return z, cache, is_t

    def gradients(self, t, margin: float, n_valid: int):
        """Forward and backward pass of triplets ``t``: per entry its loss and count of
        non-negative hinges, the latents; the gradients in the model's buffer."""
        z, cache, is_t = self.latents(t)
        loss, grad, n_active = triplet_loss_and_grad(z, t.shape[1], margin, n_valid)
        if self.per_context:
            grad = torch.cat([grad.masked_fill(is_t, 0.0), grad.masked_fill(~is_t, 0.0)], dim=0)
        # the loss depends on latent differences only: with one shared encoder the output bias
        # gradient is exactly zero (rounding noise dropped, see StackedMLP.backward)
        self.model.backward(grad, cache, output_bias_grad=self.per_context)
        return loss, n_active, z

    def train_batch(self, t, margin: float, n_valid: int):
        """One Adam step on triplets ``t``; per entry its loss and count of non-negative hinges."""
        loss, n_active, _ = self.gradients(t, margin, n_valid)
        self.model.step()
        return loss, n_active

    def exported(self, entries) -> dict:
        """Entry (global index, one of ``live``) -> its exported ``{"source", "target"}`` layers."""
        pos = np.searchsorted(self.live, entries)
        members = self.members(pos)
        out = dict(zip(members, self.model.export(members)))
        E = len(self.live)
        return {
            int(e): {"source": out[k], "target": out[E + k] if self.per_context else out[k]}
            for e, k in zip(entries, (int(k) for k in pos))
        }

    def without_frozen(self, keep, T, batches, margin: float):
        """The stack of the entries ``keep`` only, and None; or None and why not, where this
        device's kernels would not train them bitwise as this stack does: one batch's latents
        and gradients of those entries differ between the two stacks, or a row's latent
        depends on its batch in the smaller one."""
        pos = np.searchsorted(self.live, keep)
        members = self.members(pos)
        try:
            smaller = _Stack(self.model.select(members), self.X[pos], keep, self.per_context, self.n_s)
        except ValueError as err:  # a device without the fused Adam (torch.optim.Adam)
            return None, str(err)
        positions, n_valid = batches[0]
        t = T[:, positions]
        _, _, z = self.gradients(t, margin, n_valid)
        _, _, z_small = smaller.gradients(t[pos], margin, n_valid)
        same = torch.equal(z[pos], z_small)
        for big, small in zip(self.model.gradient_views(), smaller.model.gradient_views()):
            same = same and torch.equal(big[members], small)
        if not same:
            return None, "a smaller stack computes other latents or gradients on this device"
        if not _rows_independent(smaller.latents, T[pos], batches):
            return None, "a row's latent depends on its batch in a smaller stack on this device"
        return smaller, None


class _FreezeTracker:
    """Which entries of a stacked TL training are frozen (module doc), epoch by epoch."""

    def __init__(self, E: int, per_context: bool):
        self.E, self.per_context = E, per_context
        self.frozen_after = np.zeros(E, dtype=np.int64)
        self.fixed = np.zeros(E, dtype=bool)  # drift bound below 0.5 at the end of the last epoch
        self.drift = np.full(E, np.inf)
        self.rows_checked = False

    def combine(self, per_model_entry: np.ndarray, how=np.maximum) -> np.ndarray:
        """Per training entry from per stacked entry (the two encoders of a per-context entry)."""
        v = np.asarray(per_model_entry, dtype=np.float64)
        return how(v[: self.E], v[self.E :]) if self.per_context else v

    def changes(self, model: StackedMLP, before: torch.Tensor) -> dict:
        """Per entry: how many parameters of ``model`` (holding every entry) differ from ``before``
        and the largest change in float32 spacings at the old value (toward zero; 2**-149 at 0)."""

        def ulps(p, q):
            a = q.abs()
            spacing = (a - torch.nextafter(a, torch.zeros_like(a))).clamp_min(2.0**-149)
            return (p - q).abs() / spacing

        flats = (model.P, before)
        return {
            "changed": self.combine(model.per_entry(torch.ne, flats, reduce="sum"), np.add),
            "max_change_ulps": self.combine(model.per_entry(ulps, flats)),
        }

    def end_epoch(self, epoch, stack: _Stack, n_active, remaining, mode, rows_independent, *, exact_drift=False):
        """Update after ``epoch`` of ``stack`` (:class:`_Stack`, the entries still training) given
        each entry's count of non-negative hinges; returns the
        early-exit mode (switched off, with its reason, where an assumption fails). The drift
        bound is only refined to its maximum with ``exact_drift``."""
        quiet = n_active == 0
        if mode == "exact":
            if np.any((self.frozen_after > 0) & ~quiet):
                e = int(np.argmax((self.frozen_after > 0) & ~quiet))
                mode = (
                    f"switched off: entry {e}, frozen after epoch {self.frozen_after[e]}, had a "
                    f"hinge >= 0 in epoch {epoch}"
                )
            new = quiet & self.fixed & (self.frozen_after == 0)
            if mode == "exact" and new.any() and not self.rows_checked:
                self.rows_checked = True
                if not rows_independent():
                    mode = "switched off: a row's latent depends on its batch on this device"
            if mode == "exact":
                self.frozen_after[new] = epoch
            else:
                self.frozen_after[:] = 0
        want = np.flatnonzero(quiet & (self.frozen_after == 0))  # where a freeze could follow
        self.drift = np.full(self.E, np.inf)
        if len(want):  # (entries not yet frozen are all in the stack)
            members = stack.members(np.searchsorted(stack.live, want))
            # only "< 0.5 or not" decides; the exact maximum only for an epoch_end hook
            d = stack.model.drift_ulps(remaining, members, stop_at=None if exact_drift else 0.5)
            self.drift[want] = np.maximum(d[: len(want)], d[len(want) :]) if self.per_context else d
        self.fixed = quiet & (self.drift < 0.5)
        return mode


def _rows_independent(latents, T, batches) -> bool:
    """Whether the latents of the first batch's rows are bitwise the same in reverse order and,
    where the epoch ends with a padded batch, at their padding positions in that batch."""
    t = T[:, batches[0][0]]
    b = t.shape[1]
    z = latents(t)[0].clone()
    zr = latents(t.flip(1))[0].clone()
    same = all(torch.equal(zr[:, k * b : (k + 1) * b].flip(1), z[:, k * b : (k + 1) * b]) for k in range(3))
    positions, n_valid = batches[-1]
    if same and n_valid < b:
        zl = latents(T[:, positions])[0].clone()
        pad = b - n_valid
        same = all(torch.equal(zl[:, k * b + n_valid : (k + 1) * b], z[:, k * b : k * b + pad]) for k in range(3))
    return same
