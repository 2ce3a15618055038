import numpy as np
import pytest
import torch

from tooltransfer.methods import triplet
from tooltransfer.methods.stacked import cpp_compiler_available, init_mlp


def random_contexts(rng, D, n_per=6, n_src_cls=5, n_tgt_cls=3):
    ys = np.repeat(np.arange(n_src_cls), n_per)
    yt = np.repeat(np.arange(n_tgt_cls), n_per)
    return rng.normal(size=(len(ys), D)), ys, rng.normal(size=(len(yt), D)) + 1.0, yt


# ------------------------------------------------------------------ triplets


def test_draw_triplets_respects_labels_and_uses_both_contexts():
    ys = np.repeat(np.arange(4), 5)
    yt = np.repeat(np.arange(3), 5)
    y = np.concatenate([ys, yt])
    a, p, n = triplet.draw_triplets(ys, yt, np.random.default_rng(0))
    np.testing.assert_array_equal(a, np.arange(len(ys)))
    assert np.all(y[p] == ys) and np.all(p != a)
    assert np.all(y[n] != ys)
    all_p, all_n = [], []
    for s in range(20):
        _, p, n = triplet.draw_triplets(ys, yt, np.random.default_rng(s))
        all_p.append(p)
        all_n.append(n)
    assert np.any(np.concatenate(all_p) >= len(ys)) and np.any(np.concatenate(all_n) >= len(ys))


def test_draw_triplets_is_uniform_over_candidates():
    # anchor 0 (object 0): positives {1 (source), 3 (target)}, negatives {2, 4}
    ys, yt = np.array([0, 0, 1]), np.array([0, 1])
    rng = np.random.default_rng(1)
    draws = np.array([[t[0] for t in triplet.draw_triplets(ys, yt, rng)[1:]] for _ in range(4000)])
    assert set(draws[:, 0]) == {1, 3} and set(draws[:, 1]) == {2, 4}
    assert abs(np.mean(draws[:, 0] == 1) - 0.5) < 0.04
    assert abs(np.mean(draws[:, 1] == 2) - 0.5) < 0.04
    # string labels work the same
    p = triplet.draw_triplets(np.array(["x", "x", "y"]), np.array(["x", "y"]), np.random.default_rng(2))[1]
    assert p[0] in (1, 3)


def test_draw_by_context_picks_each_context_half_the_time_where_both_hold_a_candidate():
    # stacked rows: source 0-2 (object 0), 3-4 (object 1); target 5 (object 0), 6-7 (object 2).
    # Anchor 0: positives 1, 2 (source) and 5 (target) drawn 1/4, 1/4, 1/2 (rows: 1/3 each);
    # negatives 3, 4 (source) and 6, 7 (target), 1/4 each. Anchor 3: object 1 is not in the
    # target, so its positive is the source's row 4 every time.
    ys, yt = np.array([0, 0, 0, 1, 1]), np.array([0, 2, 2])
    rng = np.random.default_rng(3)
    draws = [triplet.draw_triplets(ys, yt, rng, "contexts") for _ in range(4000)]
    p0 = np.array([d[1][0] for d in draws])
    n0 = np.array([d[2][0] for d in draws])
    assert set(p0) == {1, 2, 5} and abs(np.mean(p0 == 5) - 0.5) < 0.04 and abs(np.mean(p0 == 1) - 0.25) < 0.04
    assert set(n0) == {3, 4, 6, 7} and abs(np.mean(n0 <= 4) - 0.5) < 0.04 and abs(np.mean(n0 == 6) - 0.25) < 0.04
    assert {d[1][3] for d in draws} == {4}
    y = np.concatenate([ys, yt])
    for a, p, n in draws[:50]:
        assert np.all(y[p] == ys) and np.all(p != a) and np.all(y[n] != ys)
    # the default draw is unchanged by the new argument
    t1 = triplet.draw_triplets(ys, yt, np.random.default_rng(7))
    t2 = triplet.draw_triplets(ys, yt, np.random.default_rng(7), "rows")
    assert all(np.array_equal(u, v) for u, v in zip(t1, t2))
    with pytest.raises(ValueError, match="tl.pair_draw: 'x' is not one of rows, contexts"):
        triplet.draw_triplets(ys, yt, rng, "x")
    with pytest.raises(ValueError, match="has a single row"):
        triplet.draw_triplets(np.array([0, 1, 1]), np.array([1]), rng, "contexts")


def test_draw_triplets_is_deterministic_for_the_rng():
    ys, yt = np.repeat(np.arange(5), 4), np.repeat(np.arange(2), 4)
    t1 = triplet.draw_triplets(ys, yt, np.random.default_rng(7))
    t2 = triplet.draw_triplets(ys, yt, np.random.default_rng(7))
    t3 = triplet.draw_triplets(ys, yt, np.random.default_rng(8))
    assert all(np.array_equal(u, v) for u, v in zip(t1, t2))
    assert not all(np.array_equal(u, v) for u, v in zip(t1, t3))


def test_draw_triplets_bad_labels():
    with pytest.raises(ValueError, match="single row"):
        triplet.draw_triplets(np.array([0, 1, 1]), np.array([1]), np.random.default_rng(0))
    with pytest.raises(ValueError, match="single object"):
        triplet.draw_triplets(np.array([0, 0]), np.array([0]), np.random.default_rng(0))


def test_schedule_draws_once_unless_redrawn():
    ys, yt = np.repeat(np.arange(4), 5), np.repeat(np.arange(2), 5)
    once = list(triplet.triplet_schedule(ys, yt, 3, 3))
    redraw = list(triplet.triplet_schedule(ys, yt, 3, 3, redraw_each_epoch=True))
    as_set = [set(map(tuple, e)) for e in once]
    assert as_set[0] == as_set[1] == as_set[2]  # same triplets, new order
    assert not np.array_equal(once[0], once[1])
    assert set(map(tuple, redraw[1])) != as_set[1]
    assert all(sorted(e[:, 0]) == list(range(len(ys))) for e in once + redraw)


def test_epoch_batches_have_one_shape():
    """Known answer: the default protocol's 200 anchors in batches of 32 are six full batches
    and a seventh with the last 8 triplets completed by the epoch's first 24."""
    batches = triplet.epoch_batches(200, 32)
    assert [n for _, n in batches] == [32] * 6 + [8]
    assert all(len(pos) == 32 for pos, _ in batches)
    np.testing.assert_array_equal(batches[0][0], np.arange(32))
    np.testing.assert_array_equal(batches[-1][0], np.r_[192:200, 0:24])
    assert [(p.tolist(), n) for p, n in triplet.epoch_batches(5, 32)] == [([0, 1, 2, 3, 4], 5)]
    assert [n for _, n in triplet.epoch_batches(64, 32)] == [32, 32]


def test_padding_triplets_enter_neither_loss_nor_gradient():
    """The padded batch's loss, gradient and count are those of its real triplets alone; the
    padding's rows get exactly zero gradient."""
    gen = torch.Generator().manual_seed(3)
    b, n_valid = 8, 3
    z = torch.randn(2, 3 * b, 5, generator=gen)
    z[:, 2 * b + n_valid :] = z[:, n_valid:b]  # padding triplets with positive hinges: A == N
    real = torch.cat([z[:, k * b : k * b + n_valid] for k in range(3)], dim=1)
    loss, grad, count = triplet.triplet_loss_and_grad(z.clone(), b, 1.0, n_valid)
    loss_r, grad_r, count_r = triplet.triplet_loss_and_grad(real.clone(), n_valid, 1.0)
    np.testing.assert_allclose(loss.numpy(), loss_r.numpy(), rtol=1e-6)
    assert torch.equal(count, count_r)
    for k in range(3):
        assert torch.equal(grad[:, k * b : k * b + n_valid], grad_r[:, k * n_valid : (k + 1) * n_valid])
        assert torch.all(grad[:, k * b + n_valid : (k + 1) * b] == 0)
    full_loss, _, full_count = triplet.triplet_loss_and_grad(z.clone(), b, 1.0)
    assert torch.all(full_count > count)  # the padding would have counted (and changed the loss)
    assert not torch.allclose(full_loss, loss)


# ------------------------------------------------------------------ training equals the naive model


def naive_encoder(dims, seed, gen_layers):
    mods = []
    for i, (w, b) in enumerate(gen_layers):
        lin = torch.nn.Linear(w.shape[1], w.shape[0])
        with torch.no_grad():
            lin.weight.copy_(w)
            lin.bias.copy_(b)
        mods.append(lin)
        if i < len(gen_layers) - 1:
            mods.append(torch.nn.ReLU())
    return torch.nn.Sequential(*mods)


def train_naive(Xs, ys, Xt, yt, seed, *, hidden, latent, epochs, batch, lr, per_context=False):
    """The textbook loop: nn.Sequential + torch.optim.Adam + nn.TripletMarginLoss, fp32."""
    gen = torch.Generator().manual_seed(seed)
    dims = [Xs.shape[1], *hidden, latent]
    enc_s = naive_encoder(dims, seed, init_mlp(gen, dims))
    enc_t = naive_encoder(dims, seed, init_mlp(gen, dims)) if per_context else enc_s
    params = list(enc_s.parameters()) + (list(enc_t.parameters()) if per_context else [])
    opt = torch.optim.Adam(params, lr=lr)
    loss_fn = torch.nn.TripletMarginLoss(margin=1.0)
    X = torch.tensor(np.vstack([Xs, Xt]), dtype=torch.float32)
    n_s = len(Xs)

    def embed(rows):
        out = enc_s(X[rows])
        if per_context:
            out = torch.where((rows >= n_s)[:, None], enc_t(X[rows]), out)
        return out

    for T in triplet.triplet_schedule(ys, yt, seed, epochs):
        for s in range(0, len(T), batch):
            t = torch.from_numpy(T[s : s + batch])
            opt.zero_grad()
            loss_fn(embed(t[:, 0]), embed(t[:, 1]), embed(t[:, 2])).backward()
            opt.step()
    return enc_s, enc_t


@pytest.mark.parametrize("per_context", [False, True])
def test_fp32_training_equals_the_naive_pytorch_loop(per_context):
    rng = np.random.default_rng(0)
    Xs, ys, Xt, yt = random_contexts(rng, D=7)
    kw = dict(hidden=(16, 12), latent=6, epochs=3, batch=8, lr=1e-3)
    enc_s, enc_t = train_naive(Xs, ys, Xt, yt, 11, per_context=per_context, **kw)
    enc = triplet.fit_triplet_encoders(
        [Xs],
        [ys],
        [Xt],
        [yt],
        [11],
        hidden=kw["hidden"],
        latent_dim=kw["latent"],
        epochs=kw["epochs"],
        batch_size=kw["batch"],
        lr=kw["lr"],
        per_context=per_context,
        standardize="none",
        precision="fp32",
        device="cpu",
    )
    for ctx, naive in (("source", enc_s), ("target", enc_t)):
        mine = enc.layers[0][ctx]
        lins = [m for m in naive if isinstance(m, torch.nn.Linear)]
        for i, ((w, b), lin) in enumerate(zip(mine, lins)):
            np.testing.assert_allclose(w, lin.weight.detach().numpy().T, rtol=1e-4, atol=2e-6)
            if i < len(mine) - 1 or per_context:
                np.testing.assert_allclose(b, lin.bias.detach().numpy(), rtol=1e-4, atol=2e-6)
    # the shared encoder's output bias gets no gradient: the loss only sees latent differences
    if not per_context:
        init_b = init_mlp(torch.Generator().manual_seed(11), [7, 16, 12, 6])[-1][1].numpy()
        np.testing.assert_array_equal(enc.layers[0]["source"][-1][1], init_b)
        Z = enc.transform(0, Xs)
        Zn = enc_s(torch.tensor(Xs, dtype=torch.float32)).detach().numpy()
        np.testing.assert_allclose(Z - Z.mean(0), Zn - Zn.mean(0), atol=2e-5)


def test_stacked_equals_one_by_one_with_different_dims():
    rng = np.random.default_rng(1)
    data = [random_contexts(rng, D) for D in (100, 60, 30)]
    seeds = [5, 6, 7]
    kw = dict(hidden=(32, 16), latent_dim=8, epochs=4, batch_size=8, lr=1e-3, precision="fp32")
    stacked = triplet.fit_triplet_encoders(*[[d[i] for d in data] for i in range(4)], seeds, **kw)
    for e, (d, s) in enumerate(zip(data, seeds)):
        alone = triplet.fit_triplet_encoders([d[0]], [d[1]], [d[2]], [d[3]], [s], **kw)
        for ctx, X in (("source", d[0]), ("target", d[2])):
            np.testing.assert_allclose(stacked.transform(e, X, ctx), alone.transform(0, X, ctx), rtol=1e-4, atol=1e-5)
        np.testing.assert_allclose(stacked.final_loss[e], alone.final_loss[0], rtol=1e-4)
        # padding never leaks: the exported first layer has the entry's own width
        assert stacked.layers[e]["source"][0][0].shape == (d[0].shape[1], 32)


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_seeded_rerun_is_bitwise_identical(precision):
    rng = np.random.default_rng(2)
    data = [random_contexts(rng, D) for D in (9, 5)]
    args = [[d[i] for d in data] for i in range(4)]
    kw = dict(hidden=(16,), latent_dim=4, epochs=3, batch_size=8, precision=precision)
    a = triplet.fit_triplet_encoders(*args, [1, 2], **kw)
    b = triplet.fit_triplet_encoders(*args, [1, 2], **kw)
    c = triplet.fit_triplet_encoders(*args, [1, 3], **kw)
    assert a.dtype == ("float32" if precision == "fp32" else "bfloat16")
    np.testing.assert_array_equal(a.transform(1, data[1][2], "target"), b.transform(1, data[1][2], "target"))
    np.testing.assert_array_equal(a.final_loss, b.final_loss)
    assert not np.array_equal(a.transform(1, data[1][0]), c.transform(1, data[1][0]))
    np.testing.assert_array_equal(a.transform(0, data[0][0]), c.transform(0, data[0][0]))


# ------------------------------------------------------------------ known answer: transfer works


def rotated_contexts(seed):
    """A 5 x 5 grid of objects; the target is the source rotated by 90 degrees, scaled and moved."""
    rng = np.random.default_rng(seed)
    grid = np.arange(5) * 2.0 - 4
    means = np.array([(a, b) for a in grid for b in grid])
    y = np.repeat(np.arange(len(means)), 10)
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    Xs = means[y] + rng.normal(scale=0.15, size=(len(y), 2))
    Xt = 1.5 * (means[y] + rng.normal(scale=0.15, size=(len(y), 2))) @ R.T + 20.0
    return Xs, Xt, y, np.array([6, 8, 16, 18])  # novel objects: interior grid points


def ncm_accuracy(Z_train, y_train, Z_test, y_test):
    classes = np.unique(y_train)
    mu = np.stack([Z_train[y_train == c].mean(0) for c in classes])
    pred = classes[np.argmin(((Z_test[:, None] - mu[None]) ** 2).sum(-1), axis=1)]
    return np.mean(pred == y_test)


@pytest.mark.parametrize("per_context", [False, True])
def test_latent_space_transfers_novel_objects(per_context):
    Xs, Xt, y, novel = rotated_contexts(0)
    shared = ~np.isin(y, novel)
    nov = ~shared
    # without transfer, source class means do not describe the target (chance is 0.25)
    assert ncm_accuracy(Xs[nov], y[nov], Xt[nov], y[nov]) <= 0.5
    seen = []
    enc = triplet.fit_triplet_encoders(
        [Xs],
        [y],
        [Xt[shared]],
        [y[shared]],
        [0],
        hidden=(64, 32),
        latent_dim=8,
        epochs=40,
        lr=1e-3,
        per_context=per_context,
        standardize="per_context" if per_context else "pooled",
        log_every=10,
        progress=lambda epoch, losses: seen.append((epoch, losses.copy())),
    )
    assert [e for e, _ in seen] == [10, 20, 30, 40]
    assert seen[-1][1].shape == (1,) and seen[-1][1][0] < seen[0][1][0]
    Zs, Zt = enc.transform(0, Xs[nov], "source"), enc.transform(0, Xt[nov], "target")
    assert ncm_accuracy(Zs, y[nov], Zt, y[nov]) > 0.9
    # same-object rows of the two contexts lie closer than different-object rows
    d = np.linalg.norm(Zs[:, None] - Zt[None], axis=-1)
    same = y[nov][:, None] == y[nov][None]
    assert d[same].mean() < 0.5 * d[~same].mean()


# ------------------------------------------------------------------ input checks and transform


def test_bad_inputs_raise_one_clear_error():
    rng = np.random.default_rng(3)
    Xs, ys, Xt, yt = random_contexts(rng, 4)
    kw = dict(hidden=(4,), latent_dim=2, epochs=1)
    with pytest.raises(ValueError, match="X_source"):
        triplet.fit_triplet_encoders([Xs], [ys], [Xt], [yt], [1, 2], **kw)
    with pytest.raises(ValueError, match="features"):
        triplet.fit_triplet_encoders([Xs], [ys], [Xt[:, :3]], [yt], [1], **kw)
    with pytest.raises(ValueError, match="rows"):
        triplet.fit_triplet_encoders([Xs, Xs[:-1]], [ys, ys[:-1]], [Xt, Xt], [yt, yt], [1, 2], **kw)
    with pytest.raises(ValueError, match="standardize"):
        triplet.fit_triplet_encoders([Xs], [ys], [Xt], [yt], [1], standardize="zscore", **kw)
    bad = Xs.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        triplet.fit_triplet_encoders([bad], [ys], [Xt], [yt], [1], **kw)
    enc = triplet.fit_triplet_encoders([Xs], [ys], [Xt], [yt], [1], **kw)
    with pytest.raises(ValueError, match="features"):
        enc.transform(0, Xs[:, :2])
    with pytest.raises(ValueError, match="side"):
        enc.transform(0, Xs, "other")
    with pytest.raises(IndexError):
        enc.transform(1, Xs)


def test_transform_standardises_with_the_training_statistics():
    rng = np.random.default_rng(4)
    Xs, ys, Xt, yt = random_contexts(rng, 3)
    kw = dict(hidden=(5,), latent_dim=2, epochs=1, precision="fp32")
    pooled = triplet.fit_triplet_encoders([Xs], [ys], [Xt], [yt], [1], standardize="pooled", **kw)
    m, s = pooled.stats[0]["source"]
    np.testing.assert_allclose(m, np.vstack([Xs, Xt]).mean(0))
    np.testing.assert_allclose(s, np.vstack([Xs, Xt]).std(0))
    per = triplet.fit_triplet_encoders([Xs], [ys], [Xt], [yt], [1], standardize="per_context", **kw)
    np.testing.assert_allclose(per.stats[0]["target"][0], Xt.mean(0))
    const = Xs.copy()
    const[:, 1] = 5.0
    none = triplet.fit_triplet_encoders([const], [ys], [Xt], [yt], [1], standardize="none", **kw)
    np.testing.assert_array_equal(none.stats[0]["source"][1], 1.0)
    # a row standardised by hand through the same layers gives the same latent
    W = pooled.layers[0]["source"]
    h = np.maximum((Xs[:2] - m) / s @ W[0][0] + W[0][1], 0) @ W[1][0] + W[1][1]
    np.testing.assert_allclose(pooled.transform(0, Xs[:2]), h, rtol=1e-6)


# ------------------------------------------------------------------ the stacked model itself

needs_compiler = pytest.mark.skipif(
    not cpp_compiler_available(), reason="no C++ compiler for torch.compile's CPU kernels"
)


#: the stacked model's arithmetics: compute dtype and Adam update
STACK_ARITHMETICS = pytest.mark.parametrize(
    "dtype, update",
    [
        (torch.float32, "eager"),
        (torch.bfloat16, "eager"),
        pytest.param(torch.bfloat16, "compiled", marks=needs_compiler),
    ],
)


@STACK_ARITHMETICS
def test_padding_stays_exactly_zero(dtype, update):
    from tooltransfer.methods.stacked import StackedMLP

    gens = [torch.Generator().manual_seed(s) for s in (1, 2)]
    layers = [init_mlp(gens[0], [6, 8, 3]), init_mlp(gens[1], [2, 8, 5])]
    model = StackedMLP(layers, lr=1e-2, device="cpu", dtype=dtype, update=update)
    x = torch.zeros(2, 7, 6)
    x[0] = torch.randn(7, 6)
    x[1, :, :2] = torch.randn(7, 2)
    with torch.no_grad():
        for _ in range(5):
            out, cache = model.forward(x.to(dtype))
            g = torch.randn_like(out)
            g[0, :, 3:] = 0.0  # entry 0 has 3 outputs: its padded outputs get no gradient
            model.backward(g, cache)
            model.step()
    assert torch.all(model.W[0][1, :, 2:] == 0)  # entry 1: padded input columns
    assert torch.all(model.W[1][0, 3:, :] == 0)  # entry 0: padded output rows
    assert torch.all(model.b[1][0, 3:] == 0)
    exported = model.export()
    assert exported[1][0][0].shape == (2, 8) and exported[0][1][0].shape == (8, 3)
    assert not np.allclose(exported[0][0][0], layers[0][0][0].numpy().T)  # it did train


def test_resolve_update():
    from tooltransfer.methods.stacked import COMPILE_MIN_UPDATES, resolve_update

    bf16, fp32 = torch.bfloat16, torch.float32
    assert resolve_update("auto", "cpu", bf16, COMPILE_MIN_UPDATES, compiler=True) == "compiled"
    assert resolve_update("auto", "cpu", bf16, COMPILE_MIN_UPDATES / 2) == "eager"
    assert resolve_update("auto", "cpu", fp32, 1e15) == "eager"
    assert resolve_update("auto", "cuda", bf16, 1e15) == "eager"
    assert resolve_update("eager", "cpu", bf16, 1e15) == "eager"
    assert resolve_update("compiled", "cpu", bf16, 1, compiler=True) == "compiled"
    with pytest.raises(ValueError, match="update: 'compiled' needs the bf16"):
        resolve_update("compiled", "cpu", fp32, 1e15)
    assert resolve_update("auto", "cpu", bf16, 1e15, compiler=False) == "eager"
    with pytest.raises(ValueError, match="update: 'compiled' needs a C[+][+] compiler"):
        resolve_update("compiled", "cpu", bf16, 1e15, compiler=False)
    with pytest.raises(ValueError, match="update: 'fused' is not one of"):
        resolve_update("fused", "cpu", bf16, 1)


def test_cpp_compiler_detection(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CXX", raising=False)
    assert cpp_compiler_available() is False
    from tooltransfer.methods.stacked import COMPILE_MIN_UPDATES, resolve_update

    # detected where it decides: without a compiler a large bf16 job stays eager, "compiled" is refused
    assert resolve_update("auto", "cpu", torch.bfloat16, COMPILE_MIN_UPDATES) == "eager"
    with pytest.raises(ValueError, match="update: 'compiled' needs a C[+][+] compiler"):
        resolve_update("compiled", "cpu", torch.bfloat16, 1)


def test_resolve_update_asks_for_the_compiler_only_where_it_decides(monkeypatch):
    import tooltransfer.methods.stacked as stacked

    asked = []
    monkeypatch.setattr(stacked, "cpp_compiler_available", lambda: asked.append(1) or True)
    bf16 = torch.bfloat16
    assert stacked.resolve_update("auto", "cpu", bf16, stacked.COMPILE_MIN_UPDATES / 2) == "eager"
    assert stacked.resolve_update("auto", "cpu", torch.float32, 1e15) == "eager"
    assert stacked.resolve_update("eager", "cpu", bf16, 1e15) == "eager"
    assert asked == []
    assert stacked.resolve_update("auto", "cpu", bf16, stacked.COMPILE_MIN_UPDATES) == "compiled"
    assert asked == [1]


def test_flat_adam_is_fused_torch_adam_bitwise():
    """Known answer: torch.optim.Adam(fused=True), step for step, on the same gradients."""
    from tooltransfer.methods.stacked import FlatAdam

    gen = torch.Generator().manual_seed(1)
    n, lr = 5000, 1e-4
    p = torch.randn(n, generator=gen)
    ref = p.clone()
    p.grad, ref.grad = torch.zeros(n), torch.zeros(n)
    ours = FlatAdam(p, lr=lr, betas=(0.9, 0.999), eps=1e-8)
    theirs = torch.optim.Adam([ref], lr=lr, betas=(0.9, 0.999), eps=1e-8, fused=True)
    for t in range(40):
        scale = 10.0 ** torch.empty(n).uniform_(-8, 0, generator=gen)
        g = torch.randn(n, generator=gen) * scale
        if t >= 30:  # zero gradients: Adam keeps moving on its moments
            g.zero_()
        p.grad.copy_(g)
        ref.grad.copy_(g)
        ours.step()
        theirs.step()
        assert torch.equal(p, ref), t
    state = theirs.state[ref]
    assert torch.equal(ours.exp_avg, state["exp_avg"]) and torch.equal(ours.exp_avg_sq, state["exp_avg_sq"])
    assert ours.t == int(state["step"]) == 40


@pytest.mark.parametrize("compiled", [False, pytest.param(True, marks=needs_compiler)])
def test_adam_update_is_torch_adam(compiled):
    """Known answer: torch.optim.Adam on the same (bf16) gradients, and its bf16 copy."""
    from tooltransfer.methods.stacked import adam_update, compiled_adam_update

    gen = torch.Generator().manual_seed(0)
    n, lr, betas = 1000, 1e-3, (0.9, 0.999)
    p = torch.randn(n, generator=gen)
    ref = p.clone().requires_grad_(False)
    opt = torch.optim.Adam([ref], lr=lr, betas=betas, eps=1e-8)
    m, v, pc = torch.zeros(n), torch.zeros(n), torch.empty(n, dtype=torch.bfloat16)
    update = compiled_adam_update() if compiled else adam_update
    for t in range(1, 31):
        # gradients over ten orders of magnitude, rounded to bf16 as the backward pass gives them
        scale = 10.0 ** torch.empty(n).uniform_(-10, 0, generator=gen)
        g = (torch.randn(n, generator=gen) * scale).bfloat16()
        ref.grad = g.float()
        opt.step()
        update(
            p,
            g,
            m,
            v,
            pc,
            torch.tensor(lr / (1 - betas[0] ** t)),
            torch.tensor((1 - betas[1] ** t) ** 0.5),
            beta1=betas[0],
            beta2=betas[1],
            eps=1e-8,
        )
        np.testing.assert_allclose(p.numpy(), ref.numpy(), rtol=0, atol=1e-6)
        # moments to float32 rounding of the largest gradient (the lerp is computed differently)
        np.testing.assert_allclose(m.numpy(), opt.state[ref]["exp_avg"].numpy(), rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(v.numpy(), opt.state[ref]["exp_avg_sq"].numpy(), rtol=1e-5, atol=1e-7)
        assert torch.equal(pc, p.bfloat16())
    assert (p - torch.randn(n, generator=torch.Generator().manual_seed(0))).abs().max() > 1e-3


@needs_compiler
def test_compiled_update_trains_like_the_eager_one():
    """Same encoders, same triplets: the compiled and the eager update give the same latents."""
    rng = np.random.default_rng(3)
    data = [random_contexts(rng, D) for D in (9, 5)]
    args = [[d[i] for d in data] for i in range(4)]
    kw = dict(hidden=(16,), latent_dim=4, epochs=3, batch_size=8, precision="bf16")
    eager = triplet.fit_triplet_encoders(*args, [1, 2], update="eager", **kw)
    comp = triplet.fit_triplet_encoders(*args, [1, 2], update="compiled", **kw)
    again = triplet.fit_triplet_encoders(*args, [1, 2], update="compiled", **kw)
    assert (eager.update, comp.update) == ("eager", "compiled")
    for e, d in enumerate(data):
        np.testing.assert_allclose(comp.transform(e, d[0]), eager.transform(e, d[0]), atol=0.02)
        np.testing.assert_array_equal(comp.transform(e, d[0]), again.transform(e, d[0]))
