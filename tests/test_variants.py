"""protocol.variant: one switch for every evaluation decision, individual keys overriding it."""

import pytest
from conftest import load_config

from tooltransfer import provenance
from tooltransfer.evaluation import variants
from tooltransfer.evaluation.params import ProtocolParams
from tooltransfer.plan import ConfigError, validate_config


def test_the_default_config_leaves_every_decision_to_the_released_variant():
    config = load_config()
    assert config["protocol"]["variant"] == "released"
    for section, key in variants.DECISIONS:
        assert config[section][key] is None, f"{section}.{key} should be null (set by the variant)"
    resolved = variants.resolve(config)
    assert resolved["protocol"]["object_splits"] == "released"
    assert resolved["protocol"]["augment_source"] == "novel"
    assert resolved["protocol"]["transfer_rows"] == "alignment"
    assert resolved["protocol"]["augment_baselines"] is False and resolved["protocol"]["augment_transfer"] is False
    assert resolved["svm"]["standardize"] is False and resolved["svm"]["train_accuracy"] == "proba"
    assert resolved["mlp"]["standardize"] is False
    assert resolved["kema"]["sigma_mean"] == "pairs" and resolved["tables"]["std_ddof"] == 0
    assert config["kema"]["sigma_mean"] is None  # resolve copies, never edits its input
    validate_config(resolved)
    assert variants.overrides(resolved) == []


def test_equalized_selects_the_earlier_protocol_and_a_set_key_overrides_it():
    eq = variants.resolve(load_config({"protocol": {"variant": "equalized"}}))
    assert (eq["protocol"]["object_splits"], eq["protocol"]["augment_source"], eq["protocol"]["transfer_rows"]) == (
        "seeded",
        "all",
        "train_trials",
    )
    assert eq["protocol"]["augment_baselines"] and eq["protocol"]["augment_transfer"]
    assert eq["mlp"]["standardize"] and eq["svm"]["standardize"] and eq["svm"]["train_accuracy"] == "predict"
    assert eq["kema"]["sigma_mean"] == "matrix" and eq["tables"]["std_ddof"] == 1
    assert eq["protocol"]["trial_fold"] == "per_repeat"  # the earlier protocol: one fold per repeat
    assert variants.resolve(load_config())["protocol"]["trial_fold"] == "per_modality"  # the harness's
    mixed = variants.resolve(load_config({"protocol": {"transfer_rows": "train_trials"}, "tables": {"std_ddof": 1}}))
    assert mixed["protocol"]["transfer_rows"] == "train_trials" and mixed["protocol"]["object_splits"] == "released"
    assert variants.overrides(mixed) == ["protocol.transfer_rows=train_trials", "tables.std_ddof=1"]
    # a key set to the variant's own value is no override
    assert variants.overrides(variants.resolve(load_config({"svm": {"standardize": False}}))) == []
    with pytest.raises(ValueError, match="protocol.variant: 'paper'"):
        variants.decisions("paper")


def test_protocol_params_follow_the_config():
    released = ProtocolParams.from_config(load_config())
    assert released == ProtocolParams.for_variant(
        "released",
        repeats=2,
        tl=released.tl,
        kema=released.kema,
        mlp=released.mlp,
        svm=released.svm,
        sklearn=released.sklearn,
    )
    assert released.kema_variants == ("faithful", "aligned")
    assert "variants" not in released.kema and "sigma_mean" not in released.kema  # not kema() arguments
    assert "mlp_standardize" not in released.mlp and "svm_train_accuracy" not in released.svm
    eq = ProtocolParams.from_config(
        load_config({"protocol": {"variant": "equalized"}, "kema": {"variants": ["aligned"]}})
    )
    assert (eq.object_splits, eq.transfer_rows, eq.kema_sigma_mean, eq.svm_standardize) == (
        "seeded",
        "train_trials",
        "matrix",
        True,
    )
    assert eq.kema_variants == ("aligned",)
    assert ProtocolParams() == ProtocolParams.for_variant("released")  # the defaults are released's


@pytest.mark.parametrize(
    "overlay, key",
    [
        ({"protocol": {"variant": "harness"}}, "variant"),
        ({"protocol": {"transfer_rows": "everything"}}, "transfer_rows"),
        ({"protocol": {"object_splits": "fixed"}}, "object_splits"),
        ({"kema": {"variants": ["faithful", "flipped"]}}, "variants"),
        ({"kema": {"variants": []}}, "variants"),
        ({"svm": {"train_accuracy": "decision"}}, "train_accuracy"),
        ({"tables": {"std_ddof": 2}}, "std_ddof"),
    ],
)
def test_schema_rejects_bad_decisions_naming_the_key(overlay, key):
    with pytest.raises(ConfigError, match=key):
        validate_config(load_config(overlay))


def test_provenance_line_names_the_variant_and_its_overrides():
    prov = provenance.make_provenance(variants.resolve(load_config()), "default", "simulated")
    assert prov["variant"] == "released" and prov["overrides"] == []
    assert provenance.describe(prov).endswith(" · 2 repeats · seed 0 · protocol released")
    changed = variants.resolve(load_config({"protocol": {"variant": "equalized", "augment_baselines": False}}))
    line = provenance.describe(provenance.make_provenance(changed, "default", "simulated"))
    assert line.endswith(" · protocol equalized (protocol.augment_baselines=false)")
