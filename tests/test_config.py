import pytest
import yaml
from conftest import ROOT, load_config
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from tooltransfer.plan import ConfigError, make_plan

SCHEMA = str(ROOT / "workflow" / "schemas" / "config.schema.yaml")


def test_default_and_paper_configs_are_valid():
    validate(load_config(), SCHEMA)
    with open(ROOT / "config" / "paper.yaml") as f:
        paper = load_config(yaml.safe_load(f))
    validate(paper, SCHEMA)
    plan = make_plan(paper)
    assert len(plan.contexts) == 30
    assert len(plan.projections(["cross_tool"])) == 150
    assert len(plan.projections(["cross_behavior"])) == 120
    assert len(plan.projections(["cross_tool", "cross_behavior", "all_pairs"])) == 870


@pytest.mark.parametrize(
    "overlay, key",
    [
        ({"protocol": {"repeats": 0}}, "repeats"),
        ({"protocol": {"repeats": "ten"}}, "repeats"),
        ({"tasks": ["cross_everything"]}, "tasks"),
        ({"methods": ["tl", "pca"]}, "methods"),
        ({"contexts": {"tools": ["golden-spoon"]}}, "tools"),
        ({"dataset": {"source": "features", "path": None}}, "path"),
        ({"dataset": {"source": "download", "url": "http://x/y.zip", "sha256": "abc"}}, "sha256"),
        ({"tl": {"epochs": 1.5}}, "epochs"),
        ({"surprise": 1}, "surprise"),
        ({"classifiers": ["mlp", "SVM-RBF"]}, "classifiers"),
        ({"fusion": ["uniform"]}, "fusion"),
        ({"knn": {"n_neighbors": 0}}, "n_neighbors"),
    ],
)
def test_schema_rejects_bad_values_naming_the_key(overlay, key):
    with pytest.raises(WorkflowError, match=key):
        validate(load_config(overlay), SCHEMA)


def test_plan_rejects_more_shared_objects_than_exist():
    config = load_config(
        {"contexts": {"objects": ["salt", "water", "wheat", "empty"]}, "protocol": {"shared_objects": 4}}
    )
    validate(config, SCHEMA)
    with pytest.raises(ConfigError, match="protocol.shared_objects = 4 must be smaller than the 4 objects"):
        make_plan(config)


def test_plan_rejects_a_missing_raw_path(tmp_path):
    config = load_config({"dataset": {"source": "raw", "path": str(tmp_path / "nope")}})
    with pytest.raises(ConfigError, match="dataset.path: .*nope does not exist"):
        make_plan(config)


def test_default_plan_is_a_reduced_complete_grid():
    plan = make_plan(load_config())
    assert plan.source == "simulated" and plan.raw_root == "resources/raw/simulated"
    n = len(plan.contexts)
    assert n == len(plan.tools) * len(plan.behaviors)
    assert len(plan.projections(["all_pairs"])) == n * (n - 1)


def test_classifier_and_fusion_names_and_defaults_match_the_library():
    from tooltransfer import classify, fuse

    with open(SCHEMA) as f:
        props = yaml.safe_load(f)["properties"]
    assert props["classifiers"]["items"]["enum"] == list(classify.KINDS)
    assert props["fusion"]["items"]["enum"] == list(fuse.RULES)
    from tooltransfer.variants import resolve

    config = resolve(load_config())  # the default protocol (released) decides the null keys
    for section, defaults in classify.SECTIONS.items():
        assert {k: config[section][k] for k in defaults} == defaults, section
        assert set(config[section]) - set(defaults) <= {"standardize"}, section


def test_curve_plan_defaults_and_errors():
    from tooltransfer.plan import curve_plan

    config = load_config()
    plan = make_plan(config)
    # null: the Fig. 2 projection and the first cross-tool projection into its target; 1..shared_objects
    assert curve_plan(plan, config) == (
        [
            ("plastic-spoon_2-stirring-slow", "plastic-spoon_3-stirring-fast"),
            ("metal-scissor_3-stirring-fast", "plastic-spoon_3-stirring-fast"),
        ],
        list(range(1, 11)),
    )
    tiny = load_config(
        {
            "contexts": {"objects": ["chickpea", "empty", "metal-nut-bolt", "salt", "water"]},
            "protocol": {"shared_objects": 3},
        }
    )
    assert curve_plan(make_plan(tiny), tiny)[1] == [1, 2, 3]
    tasks = load_config({"curve": {"projections": ["cross_tool", ["metal-scissor_6-poke", "plastic-spoon_6-poke"]]}})
    projections, _ = curve_plan(make_plan(tasks), tasks)
    assert projections == make_plan(tasks).projections(["cross_tool"])  # the pair is cross-tool already
    with pytest.raises(ConfigError, match=r"curve.counts: \[11\] exceed protocol.shared_objects = 10"):
        bad = load_config({"curve": {"counts": [1, 11]}})
        curve_plan(make_plan(bad), bad)
    with pytest.raises(ConfigError, match=r"curve.projections\[0\]: wooden-fork_6-poke is not one of the run's"):
        bad = load_config({"curve": {"projections": [["wooden-fork_6-poke", "metal-scissor_6-poke"]]}})
        curve_plan(make_plan(bad), bad)


def test_each_transfer_step_reads_only_its_part_of_the_config():
    from tooltransfer.plan import align_config, classify_config

    config = load_config()
    align = align_config(config)
    assert set(align) == {"protocol", "tl", "kema", "methods"}
    assert not {"transfer_rows", "augment_baselines", "augment_transfer"} & set(align["protocol"])
    assert "variants" not in align["kema"]
    cls = classify_config(config)
    assert {"mlp", "svm", "knn", "dt", "rf", "ab", "gn", "classifiers", "fusion"} <= set(cls)
    assert cls["tl"] == {"device": config["tl"]["device"]} and set(cls["kema"]) == {"variants"}
    # a classifier setting is no part of the alignment's config, and the reverse
    changed = load_config({"mlp": {"epochs": 7}, "classifiers": ["knn"]})
    assert align_config(changed) == align
    assert classify_config(load_config({"tl": {"epochs": 3}})) == cls
