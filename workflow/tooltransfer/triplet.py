"""Triplet-loss (TL) knowledge transfer: an MLP encoder maps source and target features into a
shared latent space where rows of the same object lie closer than rows of different objects.

Many independent encoder trainings (e.g. every repeat × modality of a projection) train together
as one stacked model (:mod:`tooltransfer.stacked`); entry ``e`` of a call is exactly the training
it would be alone: its own seed gives its initial weights, triplets and batch order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from .device import select_device, select_precision
from .stacked import StackedMLP, cpp_compiler_available, init_mlp, mlp_apply, mlp_params, resolve_update

STANDARDIZE = ("pooled", "per_context", "none")
CONTEXTS = ("source", "target")
#: ``torch.nn.functional.pairwise_distance``'s default eps, added to the difference
PAIRWISE_EPS = 1e-6


def draw_triplets(y_source, y_target, rng: np.random.Generator):
    """One triplet per source row, as index arrays into the stacked rows ``[source; target]``.

    Anchor ``i`` is source row ``i``; its positive is a uniformly random *other* row of the same
    object and its negative a uniformly random row of a different object, both drawn from either
    context. Returns ``(anchor, positive, negative)`` int arrays of length ``len(y_source)``.
    """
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


def triplet_schedule(y_source, y_target, seed: int, epochs: int, *, redraw_each_epoch: bool = False):
    """Yield, per epoch, the ``(n_source, 3)`` triplets (A, P, N) in that epoch's batch order.

    The triplet set is drawn once (or every epoch with ``redraw_each_epoch``), then each epoch
    takes a fresh permutation; everything comes from ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    triplets = np.stack(draw_triplets(y_source, y_target, rng), axis=1)
    for epoch in range(epochs):
        if redraw_each_epoch and epoch > 0:
            triplets = np.stack(draw_triplets(y_source, y_target, rng), axis=1)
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

    def __len__(self) -> int:
        return len(self.layers)

    def transform(self, e: int, X, context: str = "source") -> np.ndarray:
        """Latent features (float64) of rows ``X`` of ``context`` ("source" | "target") under entry ``e``."""
        if not 0 <= e < len(self.layers):
            raise IndexError(f"e: entry {e} not in 0..{len(self.layers) - 1}")
        if context not in CONTEXTS:
            raise ValueError(f"context: {context!r} is neither 'source' nor 'target'")
        mean, std = self.stats[e][context]
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(mean):
            raise ValueError(f"X: expected (n, {len(mean)}) features for entry {e}, got shape {X.shape}")
        return mlp_apply(self.layers[e][context], (X - mean) / std)


def _stats(X: np.ndarray):
    mean = X.mean(axis=0)
    std = X.std(axis=0)
    return mean, np.where(std > 0, std, 1.0)


def _standardization(Xs, Xt, how):
    if how == "pooled":
        s = _stats(np.vstack([Xs, Xt]))
        return {"source": s, "target": s}
    if how == "per_context":
        return {"source": _stats(Xs), "target": _stats(Xt)}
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


def triplet_loss_and_grad(z: torch.Tensor, b: int, margin: float):
    """Per-entry mean triplet margin loss of latents ``z`` (K, 3b, L) = [A; P; N] and d(loss)/dz.

    Same as ``torch.nn.TripletMarginLoss(margin)`` (Euclidean, eps 1e-6 inside the distance).
    """
    a, p, n = z[:, :b], z[:, b : 2 * b], z[:, 2 * b :]
    dp = a - p + PAIRWISE_EPS
    dn = a - n + PAIRWISE_EPS
    d_ap = torch.linalg.vector_norm(dp, dim=-1, keepdim=True)
    d_an = torch.linalg.vector_norm(dn, dim=-1, keepdim=True)
    hinge = d_ap - d_an + margin
    loss = hinge.clamp_min(0).mean(dim=1).squeeze(-1)
    c = (hinge >= 0).to(z.dtype).div_(b)  # clamp_min passes the gradient at 0, as torch does
    tiny = torch.finfo(z.dtype).tiny
    up = dp.div_(d_ap.clamp_min(tiny)).mul_(c)
    un = dn.div_(d_an.clamp_min(tiny)).mul_(c)
    grad = torch.cat([up - un, -up, un], dim=1)
    return loss, grad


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
    per_context: bool = False,
    standardize: str = "pooled",
    device: str = "auto",
    precision: str = "auto",
    update: str = "auto",
    progress=None,
    log_every: int = 50,
) -> TripletEncoders:
    """Train one TL encoder per entry (lists indexed alike), all together; see the module doc.

    Entry ``e``: source rows ``X_source[e]`` (labels ``y_source[e]``) and target alignment rows
    ``X_target[e]``; every entry has the same row counts, input widths may differ. The encoder is
    ``D -> hidden... -> latent_dim`` (ReLU between), one shared by both contexts or, with
    ``per_context``, one per context (each row goes through its own context's encoder).
    Triplets from :func:`triplet_schedule`; mini-batches of ``batch_size`` triplets (last partial
    batch kept); Adam; inputs standardised ``pooled`` | ``per_context`` | ``none``. ``update``:
    Adam's step ``eager`` | ``compiled`` | ``auto`` (:func:`tooltransfer.stacked.resolve_update`).
    ``progress(epoch, losses)`` is called every ``log_every`` epochs and after the last one with
    each entry's mean batch loss of that epoch.
    """
    if standardize not in STANDARDIZE:
        raise ValueError(f"standardize: {standardize!r} is not one of {', '.join(STANDARDIZE)}")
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
    n_updates = n_entries * epochs * -(-n_s // batch_size) * mlp_params([D[0], *hidden, latent_dim])
    model = StackedMLP(
        layers_src + layers_tgt,
        lr=lr,
        device=dev,
        dtype=dtype,
        update=resolve_update(update, dev.type, dtype, n_updates, compiler=cpp_compiler_available()),
    )

    schedules = [
        triplet_schedule(ys[e], yt[e], seeds[e], epochs, redraw_each_epoch=redraw_each_epoch) for e in range(E)
    ]
    rows = torch.arange(E, device=dev)[:, None]
    history, last = [], None
    with torch.no_grad():
        for epoch in range(1, epochs + 1):
            T = torch.from_numpy(np.stack([next(s) for s in schedules])).to(dev)  # (E, n_s, 3)
            loss_sum = torch.zeros(E, device=dev)
            n_batches = 0
            for start in range(0, n_s, batch_size):
                t = T[:, start : start + batch_size]
                b = t.shape[1]
                idx = t.transpose(1, 2).reshape(E, 3 * b)  # [anchors, positives, negatives]
                x = X_dev[rows, idx]
                if per_context:
                    x = torch.cat([x, x], dim=0)
                z, cache = model.forward(x)
                if per_context:
                    is_t = (idx >= n_s).unsqueeze(-1)
                    z = torch.where(is_t, z[E:], z[:E])
                loss, grad = triplet_loss_and_grad(z, b, margin)
                if per_context:
                    grad = torch.cat([grad.masked_fill(is_t, 0.0), grad.masked_fill(~is_t, 0.0)], dim=0)
                # the loss depends on latent differences only: with one shared encoder the output
                # bias gradient is exactly zero (rounding noise dropped, see StackedMLP.backward)
                model.backward(grad, cache, output_bias_grad=per_context)
                model.step()
                loss_sum += loss
                n_batches += 1
            if epoch % log_every == 0 or epoch == epochs:
                last = (loss_sum / n_batches).cpu().numpy().astype(np.float64)
                history.append((epoch, last))
                if progress is not None:
                    progress(epoch, last)

    exported = model.export()
    layers = [{"source": exported[e], "target": exported[E + e] if per_context else exported[e]} for e in range(E)]
    return TripletEncoders(
        layers=layers,
        stats=stats,
        final_loss=last,
        history=history,
        device=str(dev),
        dtype=str(dtype).removeprefix("torch."),
        update=model.update,
    )
