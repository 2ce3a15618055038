"""The exact early exit of TL training: the fixed-point bound, and bitwise equality with the full
training (small encoders, so each training takes about a second)."""

import numpy as np
import pytest
import torch
from test_triplet import STACK_ARITHMETICS, needs_compiler, random_contexts

from tooltransfer.methods import triplet
from tooltransfer.methods.stacked import StackedMLP, adam_drift_ulps, adam_update, compiled_adam_update, init_mlp

# ------------------------------------------------------------------ the bound


def test_drift_ulps_known_answers():
    f32 = lambda *x: torch.tensor(x, dtype=torch.float32)  # noqa: E731
    # p = 1.5: spacing 2**-23; p = 1.0: the spacing below (toward zero) is 2**-24
    p, m, v = f32(1.5, 1.0, -1.0), f32(1e-6, 1e-6, -1e-6), f32(1e-8, 1e-8, 1e-8)
    r = adam_drift_ulps(p, m, v, step=9, remaining=0, lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    bound = 2 * 1e-3 / (1 - 0.9**10) * float(m[0]) / (float(v[0]) ** 0.5 + 1e-8)
    np.testing.assert_allclose(r.numpy(), [bound * 2**23, bound * 2**24, bound * 2**24], rtol=1e-12)
    # remaining steps: v may decay by beta2 per step, so the bound grows
    later = adam_drift_ulps(p, m, v, step=9, remaining=1000, lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    assert torch.all(later > r)
    # a zero moment never moves a parameter, even 0 itself; a zero with any moment is not fixed
    z = adam_drift_ulps(f32(0.0, 0.0, 2.0), f32(0.0, 1e-40, 0.0), f32(0.0, 0.0, 0.0), step=3, remaining=5, lr=1e-4)
    assert z[0] == 0 and z[1] > 1e3 and z[2] == 0


@pytest.mark.parametrize(
    "kind", ["torch_fused", "torch_foreach", "eager", pytest.param("compiled", marks=needs_compiler)]
)
def test_drift_bound_below_half_proves_the_parameter_fixed(kind):
    """Known answer by brute force: Adam with zero gradients for the remaining steps leaves
    every parameter whose bound is < 0.5 bitwise unchanged (and others do move: the bound is not
    vacuous), for torch.optim.Adam and both of the stacked model's updates."""
    gen = torch.Generator().manual_seed(0)
    n, lr, betas, eps = 20000, 1e-3, (0.9, 0.999), 1e-8
    p = torch.randn(n, generator=gen) * 10.0 ** torch.empty(n).uniform_(-3, 1, generator=gen)
    p[:50] = 0.0  # parameters at exactly zero
    p[50:100] = 2.0 ** torch.randint(-10, 3, (50,), generator=gen).float()  # powers of two
    ref = p.clone()
    if kind.startswith("torch"):
        opt = torch.optim.Adam(
            [ref], lr=lr, betas=betas, eps=eps, fused=kind == "torch_fused", foreach=kind == "torch_foreach" or None
        )
    m, v = torch.zeros(n), torch.zeros(n)
    pc = torch.empty(n, dtype=torch.bfloat16)
    update = compiled_adam_update() if kind == "compiled" else adam_update
    t = 0

    def step(g):
        nonlocal t
        t += 1
        if kind.startswith("torch"):
            ref.grad = g.clone()
            opt.step()
        else:
            update(
                ref,
                g.bfloat16() if kind == "compiled" else g,
                m,
                v,
                pc,
                torch.tensor(lr / (1 - betas[0] ** t)),
                torch.tensor((1 - betas[1] ** t) ** 0.5),
                beta1=betas[0],
                beta2=betas[1],
                eps=eps,
            )

    for _ in range(20):  # gradients over eight orders of magnitude, some exactly zero
        g = torch.randn(n, generator=gen) * 10.0 ** torch.empty(n).uniform_(-8, 0, generator=gen)
        g[torch.rand(n, generator=gen) < 0.1] = 0.0
        step(g)
    zero = torch.zeros(n)
    for _ in range(130):  # let the moves shrink until about half the parameters are fixed
        step(zero)
    state = (opt.state[ref]["exp_avg"], opt.state[ref]["exp_avg_sq"]) if kind.startswith("torch") else (m, v)
    remaining = 200
    r = adam_drift_ulps(ref, *state, t, remaining, lr=lr, betas=betas, eps=eps)
    fixed = r < 0.5
    start = ref.clone()
    for _ in range(remaining):
        step(zero)
    unchanged = (ref == start) & (torch.signbit(ref) == torch.signbit(start))
    assert fixed.sum() > n // 10 and (~fixed).sum() > n // 10  # both kinds are present
    assert torch.all(unchanged[fixed]), "a parameter the bound declared fixed moved"
    assert not torch.all(unchanged[~fixed])  # some of the others did move


def test_a_zero_parameter_keeps_moving_where_others_are_fixed():
    """The issue's argument fails at 0: a moment far too small to move 1.0 moves a parameter
    that is 0 at every step (the spacing there is subnormal), and the bound says so."""
    p, m, v = torch.tensor([0.0, 1.0]), torch.full((2,), 1e-30), torch.zeros(2)
    pc = torch.empty(2)
    r = adam_drift_ulps(p, m, v, 1000, 10, lr=1e-4)
    assert r[0] > 0.5 > r[1]
    seen = []
    for t in range(1001, 1011):
        adam_update(
            p,
            torch.zeros(2),
            m,
            v,
            pc,
            torch.tensor(1e-4 / (1 - 0.9**t)),
            torch.tensor((1 - 0.999**t) ** 0.5),
            beta1=0.9,
            beta2=0.999,
            eps=1e-8,
        )
        seen.append(p.tolist())
    assert len({a for a, _ in seen}) == 10 and seen[-1][0] < 0  # the zero moved at every step
    assert all(b == 1.0 for _, b in seen)


# ------------------------------------------------------------------ the assumption on the kernels


@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_a_rows_latent_does_not_depend_on_its_batch(dtype):
    """What the exit relies on (and checks at run time): the stacked forward pass gives a row the
    same latent in any position of a batch and in the shorter last batch of an epoch."""
    gen = torch.Generator().manual_seed(1)
    model = StackedMLP(
        [init_mlp(gen, [9, 64, 32, 8]), init_mlp(gen, [5, 64, 32, 8])], lr=1e-3, device="cpu", dtype=dtype
    )
    x = torch.randn(2, 96, 9, generator=gen).to(dtype)
    x[1, :, 5:] = 0
    z = model.forward(x)[0].clone()
    order = torch.randperm(96, generator=gen)
    np.testing.assert_array_equal(model.forward(x[:, order])[0].numpy(), z[:, order].numpy())
    np.testing.assert_array_equal(model.forward(x[:, 10:46])[0].numpy(), z[:, 10:46].numpy())


@pytest.mark.parametrize(
    "dtype, anchors, tail", [(torch.float32, 200, 8), (torch.bfloat16, 200, 8), (torch.bfloat16, 150, 22)]
)
def test_the_run_time_check_passes_at_paper_size_under_the_default_protocol(dtype, anchors, tail):
    """The check the exit runs at its first freeze, on a paper-size job's stack (30 encoders
    100 -> 1000 -> 500 -> 250 -> 125) with the default protocol's anchors (aug 200, noaug 150) in
    batches of 32: every batch has 96 rows, the last one padded, and the check holds."""
    gen = torch.Generator().manual_seed(0)
    E, n_rows = 30, 400
    model = StackedMLP(
        [init_mlp(gen, [100, 1000, 500, 250, 125]) for _ in range(E)], lr=1e-4, device="cpu", dtype=dtype
    )
    X = torch.randn(E, n_rows, 100, generator=gen).to(dtype)
    rng = np.random.default_rng(0)
    T = torch.from_numpy(np.stack([rng.integers(0, n_rows, (anchors, 3)) for _ in range(E)]))
    rows = torch.arange(E)[:, None]

    def latents(t):
        z, cache = model.forward(X[rows, t.transpose(1, 2).reshape(E, -1)])
        return z, cache, None

    batches = triplet.epoch_batches(anchors, 32)
    assert batches[-1][1] == tail and {len(p) for p, _ in batches} == {32}
    assert triplet._rows_independent(latents, T, batches)


# ------------------------------------------------------------------ bitwise equal to full training


def stack(seed=0):
    """Three entries of 30 anchors: batches of 8 end with a padded one (6 triplets + 2 padding)."""
    rng = np.random.default_rng(seed)
    data = [random_contexts(rng, D) for D in (9, 5, 7)]
    return [[d[i] for d in data] for i in range(4)], [1, 2, 3]


KW = dict(hidden=(16,), latent_dim=4, epochs=300, batch_size=8, lr=1e-2, log_every=25)


def assert_bitwise_equal(full, fast, args):
    assert full.epochs == fast.epochs and full.epochs_run == full.epochs
    for e in range(len(full)):
        for ctx, X in (("source", args[0][e]), ("target", args[2][e])):
            for (w1, b1), (w2, b2) in zip(full.layers[e][ctx], fast.layers[e][ctx]):
                np.testing.assert_array_equal(w1, w2)
                np.testing.assert_array_equal(b1, b2)
                assert w1.tobytes() == w2.tobytes() and b1.tobytes() == b2.tobytes()
            assert full.transform(e, X, ctx).tobytes() == fast.transform(e, X, ctx).tobytes()
    assert full.final_loss.tobytes() == fast.final_loss.tobytes()
    assert [ep for ep, _ in full.history] == [ep for ep, _ in fast.history]
    assert all(a.tobytes() == b.tobytes() for (_, a), (_, b) in zip(full.history, fast.history))


@pytest.mark.parametrize("per_context", [False, True])
@pytest.mark.parametrize(
    "precision, update", [("fp32", "eager"), ("bf16", "eager"), pytest.param("bf16", "compiled", marks=needs_compiler)]
)
def test_exit_is_bitwise_the_full_training(precision, update, per_context):
    """A stack whose entries freeze at different epochs stops early; every exported weight,
    latent feature and logged loss is bitwise that of the full 300-epoch training."""
    args, seeds = stack()
    kw = dict(KW, precision=precision, update=update, per_context=per_context)
    full = triplet.fit_triplet_encoders(*args, seeds, early_exit="never", **kw)
    fast = triplet.fit_triplet_encoders(*args, seeds, early_exit="exact", **kw)
    assert fast.early_exit == "exact" and full.early_exit == "never"
    frozen = fast.frozen_after
    assert np.all(frozen > 0) and len(set(frozen.tolist())) == 3  # three different epochs
    assert fast.epochs_run == frozen.max() < 300
    np.testing.assert_array_equal(fast.final_loss, 0.0)
    assert_bitwise_equal(full, fast, args)
    assert f"trained {fast.epochs_run} of 300 epochs" in fast.early_exit_summary()
    # each entry left the stack after the epoch it froze in: it trained exactly those epochs
    assert fast.compaction == "frozen encoders leave the stack"
    assert fast.encoder_epochs_run == frozen.sum() < 3 * fast.epochs_run
    assert full.encoder_epochs_run == 3 * 300
    assert f"{frozen.sum()} of 900 encoder-epochs trained" in fast.early_exit_summary()


def test_exit_never_triggers_while_a_hinge_is_non_negative():
    args, seeds = stack(1)
    seen = []
    enc = triplet.fit_triplet_encoders(
        *args, seeds, early_exit="exact", **KW, epoch_end=lambda epoch, s: seen.append((epoch, s))
    )
    assert [e for e, _ in seen] == list(range(1, enc.epochs_run + 1))
    active = np.stack([s["active_fraction"] for _, s in seen])
    drift = np.stack([s["drift_ulps"] for _, s in seen])
    frozen = np.stack([s["frozen"] for _, s in seen])
    assert frozen[-1].all() and not frozen[0].any()
    for e in range(len(seeds)):
        j = enc.frozen_after[e]  # frozen after epoch j: all hinges negative in epochs j - 1 and j
        assert frozen[j - 1, e] and not frozen[j - 2, e]
        assert np.all(active[j - 2 :, e] == 0) and drift[j - 2, e] < 0.5
        assert active[: j - 2, e].max() > 0 or drift[: j - 2, e].min() >= 0.5
    # a margin no encoder can meet: hinges stay >= 0, nothing ever freezes, every epoch runs
    hard = triplet.fit_triplet_encoders(*args, seeds, early_exit="exact", **{**KW, "epochs": 40}, margin=1e3)
    assert np.all(hard.frozen_after == 0) and hard.epochs_run == 40
    assert np.all(hard.active_fraction == 1.0)


def test_redrawn_triplets_switch_the_exit_off():
    args, seeds = stack()
    kw = dict(KW, epochs=150, redraw_each_epoch=True)
    enc = triplet.fit_triplet_encoders(*args, seeds, early_exit="exact", **kw)
    assert enc.early_exit.startswith("switched off") and enc.epochs_run == 150
    assert np.all(enc.frozen_after == 0)
    assert "trained all 150 epochs" in enc.early_exit_summary()
    with pytest.raises(ValueError, match="early_exit: 'fast' is not one of never, exact"):
        triplet.fit_triplet_encoders(*args, seeds, early_exit="fast", **kw)


def test_epoch_end_measures_parameter_changes():
    args, seeds = stack()
    seen = []
    triplet.fit_triplet_encoders(*args, seeds, **KW, epoch_end=lambda epoch, s: seen.append(s))
    changed = np.stack([s["changed"] for s in seen])
    ulps = np.stack([s["max_change_ulps"] for s in seen])
    n_params = 9 * 16 + 16 + 16 * 4 + 4  # entry 0; its output bias never changes (shared encoder)
    assert 0 < changed[0, 0] <= n_params - 4 and ulps[0, 0] > 1e3
    assert np.all(changed[-1] == 0) and np.all(ulps[-1] == 0)  # 300 epochs: all frozen
    assert np.all((changed == 0) == (ulps == 0))


@STACK_ARITHMETICS
def test_a_selected_stack_trains_its_entries_bitwise_as_the_whole_stack(dtype, update):
    """Entries 1 and 3 of five, taken out after 20 steps, then both stacks stepped 30 more times on
    the same inputs and upstream gradients (every output bias getting one): every weight, bias and
    moment of those two entries is bitwise the same in both (the flat buffer leaves no parameter
    to Adam's scalar remainder); the other entries are not in the smaller stack."""
    gen = torch.Generator().manual_seed(4)
    dims = [(9, 16, 5), (7, 16, 3), (9, 16, 5), (4, 16, 5), (9, 16, 2)]
    kw = dict(lr=1e-2, device=torch.device("cpu"), dtype=dtype, update=update, flat_align=triplet.FLAT_ALIGN)
    big = StackedMLP([init_mlp(gen, d) for d in dims], **kw)
    assert big.P.numel() % triplet.FLAT_ALIGN == 0
    x = torch.randn(40, 5, 8, 9, generator=gen)  # 40 steps of (K, rows, in_max)
    g = torch.randn(40, 5, 8, 5, generator=gen)  # upstream gradients (K, rows, out_max)

    def step(model, entries, s):
        _, cache = model.forward(x[s][entries].to(dtype))
        model.backward(g[s][entries], cache)
        model.step()

    everyone, picked = [0, 1, 2, 3, 4], [1, 3]
    for s in range(20):
        step(big, everyone, s)
    small = big.select(picked)
    assert small.K == 2 and small.in_dims == [7, 4] and small.out_dims == [3, 5] and small.widths == big.widths
    for s in range(20, 40):
        step(big, everyone, s)
        step(small, picked, s)
    views = (big._views(t, big._w_shapes, big._b_shapes) for t in (big.P, *big.adam_state()[:2]))
    small_views = (small._views(t, small._w_shapes, small._b_shapes) for t in (small.P, *small.adam_state()[:2]))
    for (bw, bb), (sw, sb) in zip(views, small_views):
        for a, b in zip(bw + bb, sw + sb):
            assert torch.equal(a[picked], b)
    assert small.adam_state()[2] == big.adam_state()[2] == 40
    exported, small_exported = big.export(), small.export()
    for k, e in enumerate(picked):
        for (w1, b1), (w2, b2) in zip(exported[e], small_exported[k]):
            assert w1.tobytes() == w2.tobytes() and b1.tobytes() == b2.tobytes()
    with pytest.raises(ValueError, match="entries: need indices in 0..4"):
        big.select([5])
