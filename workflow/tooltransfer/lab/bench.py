"""TL training throughput: the naive one-encoder-at-a-time loop against the stacked model.

``tl_throughput`` trains paper-size encoders (D -> 1000 -> 500 -> 250 -> 125) both ways in one
run and reports encoders per minute, their ratio, an accuracy check on the same data and a
profile of where the stacked model's time goes. It is a benchmark, not a test: the numbers
depend on the machine and on whatever else runs on it (the load average is reported).

Timing: both ways train ``timed_epochs`` epochs after a warm-up epoch and the median epoch
time is extrapolated to ``epochs``; the stacked model's one-off costs (initialisation, standardisation,
export) are measured and added once per call.

Run ``python -m tooltransfer.lab.bench [n_encoders]`` to print the result as JSON.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
import torch

from ..device import cpu_has_bf16, select_device, select_precision
from ..methods.stacked import StackedMLP, init_mlp, mlp_params, resolve_update
from ..methods.triplet import fit_triplet_encoders, triplet_schedule
from ..standardize import standardizer
from ..threads import limited_threads

HIDDEN = (1000, 500, 250)
LATENT = 125


def synthetic_projection(d: int, n_source: int, n_target: int, seed: int = 0, *, noise: float = 0.5, n_eval: int = 40):
    """Two contexts seeing the same 15 objects through different sensors.

    The objects sit on a 5 x 3 grid of a 2-D property space; each context embeds it in ``d``
    dimensions by its own random linear map (the target also with an offset), plus noise. The
    middle row (objects 1, 4, 7, 10, 13) is novel: absent from the target alignment rows.
    Returns ``(Xs, ys, Xt, yt, Xn, yn)``: source rows of every object, target alignment rows of
    the shared objects and ``n_eval`` target rows of the novel ones.
    """
    rng = np.random.default_rng(seed)
    grid = np.array([(a, b) for a in range(5) for b in range(3)], dtype=float) * 2.0
    novel = np.arange(1, 15, 3)
    shared = np.setdiff1d(np.arange(15), novel)
    A_s, A_t = rng.normal(size=(2, d)), rng.normal(size=(2, d))
    offset = rng.normal(scale=3.0, size=d)

    def rows(objects, n, A, off):
        y = np.asarray(objects)[np.arange(n) % len(objects)]
        Z = grid[y] + rng.normal(scale=noise, size=(n, 2))
        return Z @ A + off + rng.normal(scale=0.3, size=(n, d)), y

    Xs, ys = rows(range(15), n_source, A_s, 0.0)
    Xt, yt = rows(shared, n_target, A_t, offset)
    Xn, yn = rows(novel, n_eval, A_t, offset)
    return Xs, ys, Xt, yt, Xn, yn


def ncm_transfer_accuracy(Zs, ys, Zn, yn) -> float:
    """Nearest-class-mean accuracy: source latent class means classify target latent rows."""
    classes = np.unique(yn)
    mu = np.stack([Zs[ys == c].mean(axis=0) for c in classes])
    pred = classes[np.argmin(((Zn[:, None] - mu[None]) ** 2).sum(-1), axis=1)]
    return float(np.mean(pred == yn))


def naive_triplet_encoder(
    Xs,
    ys,
    Xt,
    yt,
    seed,
    *,
    epochs,
    hidden=HIDDEN,
    latent_dim=LATENT,
    margin=1.0,
    lr=1e-4,
    batch_size=32,
    epoch_end=None,
):
    """The textbook loop, one encoder, fp32: ``nn.Sequential`` + ``torch.optim.Adam`` +
    ``nn.TripletMarginLoss``, with the project's initial weights, triplets and batch order.

    Returns ``(encoder, embed, final_loss)``: ``embed(X)`` standardises and encodes rows, the loss
    is the last epoch's mean batch loss; ``epoch_end(epoch)`` is called after every epoch.
    """
    X = np.vstack([Xs, Xt])
    mean, std = standardizer(X)
    dims = [X.shape[1], *hidden, latent_dim]
    mods = []
    for i, (w, b) in enumerate(init_mlp(torch.Generator().manual_seed(int(seed)), dims)):
        lin = torch.nn.Linear(dims[i], dims[i + 1])
        with torch.no_grad():
            lin.weight.copy_(w)
            lin.bias.copy_(b)
        mods += [lin, torch.nn.ReLU()]
    net = torch.nn.Sequential(*mods[:-1])
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    loss_fn = torch.nn.TripletMarginLoss(margin=margin)
    Xd = torch.tensor((X - mean) / std, dtype=torch.float32)
    for epoch, T in enumerate(triplet_schedule(ys, yt, seed, epochs), start=1):
        T = torch.from_numpy(T)
        losses = []
        for s in range(0, len(T), batch_size):
            t = T[s : s + batch_size]
            opt.zero_grad()
            loss = loss_fn(net(Xd[t[:, 0]]), net(Xd[t[:, 1]]), net(Xd[t[:, 2]]))
            loss.backward()
            opt.step()
            losses.append(loss.item())
        if epoch_end is not None:
            epoch_end(epoch)

    def embed(Xnew):
        with torch.no_grad():
            return net(torch.tensor((Xnew - mean) / std, dtype=torch.float32)).double().numpy()

    return net, embed, float(np.mean(losses))


_CATEGORIES = {
    "matmul": ("aten::bmm", "aten::baddbmm", "aten::mm", "aten::addmm", "aten::matmul"),
    # the compiled update runs as one compiled graph (the Adam step and the weights' bf16 copy)
    "optimizer": (
        "aten::_fused_adam_",
        "Optimizer.step#Adam.step",
        "aten::_foreach_",
        "## Call CompiledFxGraph",
        "Torch-Compiled Region",
    ),
    "casts_and_copies": ("aten::copy_", "aten::_to_copy", "aten::to"),
}


def _profile_split(run) -> dict:
    """Seconds of self CPU time per category in ``run()``, and the rest of the wall time."""
    from torch.profiler import ProfilerActivity, profile

    t0 = time.perf_counter()
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        run()
    wall = time.perf_counter() - t0
    split = dict.fromkeys(list(_CATEGORIES) + ["other_ops"], 0.0)
    for ev in prof.key_averages():
        sec = ev.self_cpu_time_total / 1e6
        cat = next((c for c, names in _CATEGORIES.items() if any(ev.key.startswith(n) for n in names)), "other_ops")
        split[cat] += sec
    split["python_and_dispatch"] = max(0.0, wall - sum(split.values()))
    total = sum(split.values())
    return {"wall_s": wall, "seconds": split, "fraction": {k: v / total for k, v in split.items()}}


def _timed_stacked(Xs, ys, Xt, yt, seeds, timed_epochs, *, device, precision, update="eager"):
    """One stacked training of ``len(seeds)`` encoders on the same data, timed.

    Returns the median epoch time (the first, warm-up epoch dropped) and the call's one-off
    time (set-up before the first epoch and export after the last; the compiled update's
    compilation, where this process compiles it first).
    """
    k = len(seeds)
    marks = []
    t0 = time.perf_counter()
    fit_triplet_encoders(
        [Xs] * k,
        [ys] * k,
        [Xt] * k,
        [yt] * k,
        seeds,
        epochs=timed_epochs + 1,
        device=device,
        precision=precision,
        update=update,
        log_every=1,
        progress=lambda e, losses: marks.append(time.perf_counter()),
    )
    t_end = time.perf_counter()
    epoch_s = float(np.median(np.diff(marks)))
    return epoch_s, (marks[0] - t0 - epoch_s) + (t_end - marks[-1])


def stack_scaling(
    sizes=(1, 6, 30, 90),
    d: int = 100,
    n_source: int = 300,
    n_target: int = 200,
    *,
    timed_epochs: int = 2,
    device: str = "auto",
    precision: str = "auto",
    update: str = "eager",
    seed: int = 0,
) -> list[dict]:
    """Training time per encoder-step of the stacked model for each stack size in ``sizes``.

    Says how many encoders a job must hold before the per-step fixed costs (kernel launches,
    Python) stop mattering, i.e. which job granularity the device needs.
    """
    Xs, ys, Xt, yt, _, _ = synthetic_projection(d, n_source, n_target, seed)
    steps = -(-n_source // 32)
    out = []
    for k in sizes:
        epoch_s, _ = _timed_stacked(
            Xs,
            ys,
            Xt,
            yt,
            [seed + i for i in range(k)],
            timed_epochs,
            device=device,
            precision=precision,
            update=update,
        )
        out.append({"encoders": int(k), "epoch_s": epoch_s, "ms_per_encoder_step": 1e3 * epoch_s / steps / k})
    return out


def median_seconds(fn, device: torch.device, repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls after one warm-up call (CUDA synced)."""
    sync = torch.cuda.synchronize if torch.device(device).type == "cuda" else (lambda: None)
    fn()
    times = []
    for _ in range(repeats):
        sync()
        t0 = time.perf_counter()
        fn()
        sync()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def optimizer_floor(
    n_encoders: int,
    d: int,
    *,
    device: str = "auto",
    precision: str = "auto",
    update: str = "eager",
    repeats: int = 20,
    seed: int = 0,
) -> dict:
    """Per encoder and step: the time of the stacked model's optimizer step and weight casts alone.

    These stream every parameter through memory once per step (the eager fused Adam reads
    parameter, gradient and both moments and writes three of them back, 28 bytes per float32
    parameter, and the bf16 casts of gradients and weights pass over them twice more; the
    compiled update does it all in one pass of 28 bytes), so they bound how fast any training of
    these encoders can be, however fast its matmuls: the naive step time divided by this floor
    is the largest speed-up the stacked model could reach.
    """
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    gen = torch.Generator().manual_seed(seed)
    layers = [init_mlp(gen, [d, *HIDDEN, LATENT]) for _ in range(n_encoders)]
    model = StackedMLP(layers, lr=1e-4, device=dev, dtype=dtype, update=update)
    grads = model.G if update == "eager" else model._Gc
    grads.normal_(generator=torch.Generator(device=dev).manual_seed(seed))

    def median_ms(fn) -> float:
        return 1e3 * median_seconds(fn, dev, repeats)

    n_params = int(model.P.numel())
    adam_ms = median_ms(model.step)
    if dtype == torch.float32 or update == "compiled":  # nothing to cast, or cast in the update
        cast_ms = 0.0
    else:  # the weights' cast before the forward pass and the gradients' after the backward
        G32, Gc = model.G[: model._n_w], model._Gc
        cast_ms = median_ms(model.compute_weights) + median_ms(lambda: G32.copy_(Gc))
    return {
        "update": update,
        "n_params_per_encoder": n_params // n_encoders,
        "adam_ms_per_encoder_step": adam_ms / n_encoders,
        "cast_ms_per_encoder_step": cast_ms / n_encoders,
        "adam_bytes_per_param": ADAM_BYTES_PER_PARAM,
        "adam_effective_GBps": ADAM_BYTES_PER_PARAM * n_params / (adam_ms * 1e-3) / 1e9,
    }


#: bytes Adam moves per float32 parameter and step: reads p, g, m, v; writes p, m, v (fp32 g);
#: the compiled update reads a bf16 g and also writes the bf16 weights: 28 as well
ADAM_BYTES_PER_PARAM = 28


def step_flops(dims, rows: int) -> int:
    """Matmul FLOPs of one training step of an MLP with widths ``dims`` on ``rows`` rows:
    forward, weight gradient and input gradient (none for the first layer's input)."""
    layers = [dims[i] * dims[i + 1] for i in range(len(dims) - 1)]
    return 2 * rows * (3 * sum(layers) - layers[0])


def step_bytes(n_params: int, compute_bytes: int) -> int:
    """Bytes one step must move per encoder whatever the kernels: Adam's pass over float32
    parameter, gradient and moments, and the weights read twice (forward and input-gradient
    matmuls) and their gradient written once in the compute dtype."""
    return n_params * (ADAM_BYTES_PER_PARAM + 3 * compute_bytes)


def roofline(
    n_encoders: int,
    d: int,
    naive_step_ms: float,
    *,
    rows: int = 96,
    device: str = "auto",
    precision: str = "auto",
    repeats: int = 10,
) -> dict:
    """The fastest any stacked step of these encoders could be here, from two measurements.

    Memory: :func:`step_bytes` at the streaming bandwidth of an in-place pass over a buffer as
    large as what a step streams (16 bytes per parameter: float32 parameter and moments, bf16
    gradient and weights; a large cache holding a small stack shows up as more bandwidth).
    Compute: :func:`step_flops` at the rate the device's batched matmuls reach on the encoder's
    layer shapes alone, their operands hot in cache.
    The floor is the sum (no overlap) or the larger (perfect overlap) of the two; dividing the
    naive step time by it bounds the ratio the benchmark can reach.
    """
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    dims = [d, *HIDDEN, LATENT]
    n_params = mlp_params(dims)
    K = n_encoders

    def median_s(fn) -> float:
        return median_seconds(fn, dev, repeats)

    buf = torch.ones(4 * K * n_params, device=dev)
    bandwidth = 2 * buf.numel() * 4 / median_s(lambda: buf.mul_(1.0))  # read + write
    buf = None  # freed before the matrix products
    mm_s = 0.0
    for i in range(len(dims) - 1):
        W = torch.randn(K, dims[i + 1], dims[i], device=dev).to(dtype)
        H = torch.randn(K, dims[i], rows, device=dev).to(dtype)
        G = torch.randn(K, dims[i + 1], rows, device=dev).to(dtype)
        mm_s += median_s(lambda W=W, H=H: torch.bmm(W, H))  # forward
        mm_s += median_s(lambda G=G, H=H: torch.bmm(G, H.transpose(1, 2)))  # weight gradient
        if i > 0:
            mm_s += median_s(lambda W=W, G=G: torch.bmm(W.transpose(1, 2), G))  # input gradient
    flops = step_flops(dims, rows)
    memory_ms = 1e3 * step_bytes(n_params, torch.finfo(dtype).bits // 8) / bandwidth
    compute_ms = 1e3 * mm_s / K
    return {
        "bandwidth_GBps": bandwidth / 1e9,
        "matmul_TFLOPS": K * flops / mm_s / 1e12,
        "bytes_per_encoder_step": step_bytes(n_params, torch.finfo(dtype).bits // 8),
        "flops_per_encoder_step": flops,
        "memory_ms_per_encoder_step": memory_ms,
        "compute_ms_per_encoder_step": compute_ms,
        "max_ratio_no_overlap": naive_step_ms / (memory_ms + compute_ms),
        "max_ratio_perfect_overlap": naive_step_ms / max(memory_ms, compute_ms),
    }


def tl_throughput(
    n_encoders: int = 30,
    d: int = 100,
    n_source: int = 300,
    n_target: int = 200,
    *,
    epochs: int = 500,
    timed_epochs: int = 3,
    naive_encoders: int = 2,
    accuracy_epochs: int = 30,
    accuracy_seeds: int = 5,
    device: str = "auto",
    precision: str = "auto",
    update: str = "auto",
    threads: int | None = None,
    seed: int = 0,
    profile: bool = True,
    stack_sizes=(1, 6, 30, 90),
) -> dict:
    """Encoders per minute, naive loop vs stacked model, with accuracy and profile evidence.

    ``update`` is resolved for the benchmarked job (``n_encoders`` trained for ``epochs``), as
    the workflow resolves it per job, and used for every stacked training of the run.
    ``threads`` limits torch's intra-op and the BLAS threads for the run (restored afterwards).
    """
    with limited_threads(threads):
        return _tl_throughput(
            n_encoders,
            d,
            n_source,
            n_target,
            epochs=epochs,
            timed_epochs=timed_epochs,
            naive_encoders=naive_encoders,
            accuracy_epochs=accuracy_epochs,
            accuracy_seeds=accuracy_seeds,
            device=device,
            precision=precision,
            update=update,
            seed=seed,
            profile=profile,
            stack_sizes=stack_sizes,
        )


def _tl_throughput(
    n_encoders,
    d,
    n_source,
    n_target,
    *,
    epochs,
    timed_epochs,
    naive_encoders,
    accuracy_epochs,
    accuracy_seeds,
    device,
    precision,
    update,
    seed,
    profile,
    stack_sizes,
) -> dict:
    dev = select_device(device)
    dtype = select_precision(precision, dev)
    load_before = os.getloadavg()
    Xs, ys, Xt, yt, Xn, yn = synthetic_projection(d, n_source, n_target, seed)
    steps_per_epoch = -(-n_source // 32)
    dims = [d, *HIDDEN, LATENT]
    n_params = mlp_params(dims)
    n_updates = n_encoders * epochs * steps_per_epoch * n_params
    update = resolve_update(update, dev.type, dtype, n_updates)

    # ---- naive: one encoder at a time, fp32; median epoch time, first (warm-up) epoch dropped
    naive_epochs = []
    for k in range(naive_encoders):
        marks = []
        naive_triplet_encoder(
            Xs,
            ys,
            Xt,
            yt,
            seed + k,
            epochs=timed_epochs + 1,
            epoch_end=lambda e, marks=marks: marks.append(time.perf_counter()),
        )
        naive_epochs += list(np.diff(marks))
    naive_epoch_s = float(np.median(naive_epochs))
    naive_s = naive_epoch_s * epochs

    # ---- stacked: all encoders in one call; per-epoch time from the progress callback
    seeds = [seed + k for k in range(n_encoders)]
    stacked_epoch_s, one_off_s = _timed_stacked(
        Xs, ys, Xt, yt, seeds, timed_epochs, device=device, precision=precision, update=update
    )
    stacked_total_s = max(one_off_s, 0.0) + stacked_epoch_s * epochs
    stacked_s = stacked_total_s / n_encoders

    # ---- accuracy on the same data: naive fp32 vs the stacked model at its precision
    acc_seeds = [seed + 100 + k for k in range(accuracy_seeds)]
    naive_acc, naive_loss = [], []
    for s in acc_seeds:
        _, embed, loss = naive_triplet_encoder(Xs, ys, Xt, yt, s, epochs=accuracy_epochs)
        naive_acc.append(ncm_transfer_accuracy(embed(Xs), ys, embed(Xn), yn))
        naive_loss.append(loss)
    acc_enc = fit_triplet_encoders(
        [Xs] * len(acc_seeds),
        [ys] * len(acc_seeds),
        [Xt] * len(acc_seeds),
        [yt] * len(acc_seeds),
        acc_seeds,
        epochs=accuracy_epochs,
        device=device,
        precision=precision,
        update=update,
    )
    stacked_acc = [
        ncm_transfer_accuracy(acc_enc.transform(i, Xs, "source"), ys, acc_enc.transform(i, Xn, "target"), yn)
        for i in range(len(acc_seeds))
    ]
    untrained = fit_triplet_encoders([Xs], [ys], [Xt], [yt], [seed], epochs=1, lr=0.0)
    chance_acc = ncm_transfer_accuracy(untrained.transform(0, Xs), ys, untrained.transform(0, Xn, "target"), yn)

    result = {
        "device": str(dev),
        "dtype": str(dtype).removeprefix("torch."),
        "cpu_bf16_flags": cpu_has_bf16(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "load_average_before_after": [load_before[0], os.getloadavg()[0]],
        "shape": {
            "d": d,
            "hidden": list(HIDDEN),
            "latent": LATENT,
            "n_source": n_source,
            "n_target": n_target,
            "batch_size": 32,
            "steps_per_epoch": steps_per_epoch,
            "epochs": epochs,
        },
        "n_encoders": n_encoders,
        "timed_epochs": timed_epochs,
        "naive": {
            "encoders_timed": naive_encoders,
            "epoch_s": naive_epoch_s,
            "step_ms": 1e3 * naive_epoch_s / steps_per_epoch,
            "s_per_encoder": naive_s,
            "encoders_per_minute": 60.0 / naive_s,
        },
        "stacked": {
            "epoch_s": stacked_epoch_s,
            "one_off_s": one_off_s,
            "step_ms_per_encoder": 1e3 * stacked_epoch_s / steps_per_epoch / n_encoders,
            "s_per_encoder": stacked_s,
            "encoders_per_minute": 60.0 / stacked_s,
            "dtype": acc_enc.dtype,
            "update": update,
        },
        "ratio": naive_s / stacked_s,
        "accuracy": {
            "epochs": accuracy_epochs,
            "seeds": acc_seeds,
            "metric": "nearest-class-mean transfer accuracy on the novel objects",
            "naive_fp32": naive_acc,
            "stacked": stacked_acc,
            "naive_mean": float(np.mean(naive_acc)),
            "stacked_mean": float(np.mean(stacked_acc)),
            "naive_final_loss": naive_loss,
            "stacked_final_loss": [float(v) for v in acc_enc.final_loss],
            "untrained_encoder": chance_acc,
        },
    }
    floor = optimizer_floor(n_encoders, d, device=device, precision=precision, update=update, seed=seed)
    naive_step_ms = result["naive"]["step_ms"]
    floor_ms = floor["adam_ms_per_encoder_step"] + floor["cast_ms_per_encoder_step"]
    floor["max_ratio_with_free_matmuls"] = naive_step_ms / floor_ms
    result["optimizer_floor"] = floor
    result["roofline"] = roofline(n_encoders, d, naive_step_ms, device=device, precision=precision)
    if stack_sizes:
        result["stack_scaling"] = stack_scaling(
            stack_sizes, d, n_source, n_target, device=device, precision=precision, update=update, seed=seed
        )
    if profile:
        # one call of 3 epochs (set-up and export included, amortised over 30 steps)
        result["profile_3_epochs"] = _profile_split(
            lambda: fit_triplet_encoders(
                [Xs] * n_encoders,
                [ys] * n_encoders,
                [Xt] * n_encoders,
                [yt] * n_encoders,
                seeds,
                epochs=3,
                device=device,
                precision=precision,
                update=update,
            )
        )
    return result


def precision_agreement(
    results_a, results_b, *, condition: str = "tl", classifier: str = "mlp", modality: str = "fused"
) -> dict:
    """How far two runs' transfer accuracies differ (e.g. bf16 vs fp32), against repeat noise.

    ``results_a``/``results_b``: per-projection result dicts (``results/transfer/<setting>/*.json``)
    of the same projections and splits. Per projection, the mean accuracy over repeats of
    ``condition`` / ``classifier`` / ``modality``; returned: both means over projections, the paired
    difference (mean, std, standard error over projections) and, as the noise scale, the standard
    error of one projection's mean over its repeats (pooled over projections and both runs).
    """

    def per_projection(results):
        out = {}
        for r in results:
            acc = [
                x["accuracy"]
                for x in r["records"]
                if x["condition"] == condition and x["classifier"] == classifier and x["modality"] == modality
            ]
            if acc:
                out[r["source"], r["target"], r["setting"]] = np.asarray(acc, dtype=float)
        return out

    a, b = per_projection(results_a), per_projection(results_b)
    keys = sorted(set(a) & set(b))
    if not keys:
        raise ValueError("results_a/results_b: no projection in common")
    ma = np.array([a[k].mean() for k in keys])
    mb = np.array([b[k].mean() for k in keys])
    d = ma - mb
    reps = np.array([len(a[k]) for k in keys] + [len(b[k]) for k in keys])
    var = np.array(
        [a[k].var(ddof=1) if len(a[k]) > 1 else np.nan for k in keys]
        + [b[k].var(ddof=1) if len(b[k]) > 1 else np.nan for k in keys]
    )
    se_projection = float(np.sqrt(np.nanmean(var / reps)))
    return {
        "projections": len(keys),
        "condition": condition,
        "classifier": classifier,
        "modality": modality,
        "mean_a": float(ma.mean()),
        "mean_b": float(mb.mean()),
        "difference_mean": float(d.mean()),
        "difference_std": float(d.std(ddof=1)) if len(d) > 1 else 0.0,
        "difference_se": float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else 0.0,
        "repeat_noise_se_per_projection": se_projection,
        "projections_identical": int(np.sum(d == 0)),
    }


def summarize_benchmarks(rows) -> list[dict]:
    """Per rule: jobs, summed / mean / max seconds, summed CPU seconds and max RSS (MB).

    ``rows``: ``(rule, seconds, max_rss_mb, cpu_seconds)`` per job (see :func:`read_benchmark_dir`); sorted by
    summed seconds, largest first.
    """
    per: dict = {}
    for rule, sec, rss, cpu in rows:
        per.setdefault(rule, []).append((float(sec), float(rss), float(cpu)))
    out = []
    for rule, v in per.items():
        sec = np.array([x[0] for x in v])
        out.append(
            {
                "rule": rule,
                "jobs": len(v),
                "job_seconds": float(sec.sum()),
                "mean_s": float(sec.mean()),
                "max_s": float(sec.max()),
                "cpu_seconds": float(sum(x[2] for x in v)),
                "max_rss_mb": float(max(x[1] for x in v)),
            }
        )
    return sorted(out, key=lambda r: -r["job_seconds"])


def read_benchmark_dir(root) -> list[tuple[str, float, float, float]]:
    """``(rule, seconds, max_rss_mb, cpu_seconds)`` of every ``benchmarks/<rule>/**/*.tsv`` under ``root``."""
    import csv
    from pathlib import Path

    rows = []
    for f in sorted(Path(root).glob("*/**/*.tsv")):
        with open(f, newline="") as fh:
            for rec in csv.DictReader(fh, delimiter="\t"):
                rss, cpu = rec.get("max_rss", "NA"), rec.get("cpu_time", "NA")
                rows.append(
                    (
                        f.relative_to(root).parts[0],
                        float(rec["s"]),
                        float(rss) if rss not in ("", "NA", "-") else 0.0,
                        float(cpu) if cpu not in ("", "NA", "-") else 0.0,
                    )
                )
    return rows


def _markdown(summary) -> str:
    lines = [
        "| rule | jobs | job-seconds | CPU-seconds | mean s | max s | max RSS MB |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['rule']} | {r['jobs']} | {r['job_seconds']:.0f} | {r['cpu_seconds']:.0f} | "
        f"{r['mean_s']:.1f} | {r['max_s']:.1f} | {r['max_rss_mb']:.0f} |"
        for r in summary
    ]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    if sys.argv[1:2] == ["summary"]:  # python -m tooltransfer.lab.bench summary [benchmarks/]
        print(_markdown(summarize_benchmarks(read_benchmark_dir(sys.argv[2] if len(sys.argv) > 2 else "benchmarks"))))
    else:  # python -m tooltransfer.lab.bench [n_encoders]
        n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
        print(json.dumps(tl_throughput(n_encoders=n), indent=2))
