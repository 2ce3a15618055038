import pytest
import yaml
from conftest import ROOT, load_config, run_process

from tooltransfer.plan import ConfigError, make_plan, validate_config


def test_default_and_paper_configs_are_valid():
    validate_config(load_config())
    with open(ROOT / "config" / "paper.yaml") as f:
        paper = load_config(yaml.safe_load(f))
    validate_config(paper)
    plan = make_plan(paper)
    assert len(plan.contexts) == 30
    assert len(plan.projections(["cross_tool"])) == 150
    assert len(plan.projections(["cross_behavior"])) == 120
    assert len(plan.projections(["cross_tool", "cross_behavior", "all_pairs"])) == 870


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "config").glob("*.yaml") if p.name != "config.yaml"))
def test_every_layered_config_is_valid_over_the_default(name):
    with open(ROOT / "config" / name) as f:
        validate_config(load_config(yaml.safe_load(f)))


@pytest.mark.parametrize(
    "overlay, key",
    [
        ({"protocol": {"repeats": 0}}, "repeats"),
        ({"protocol": {"repeats": "ten"}}, "repeats"),
        ({"tasks": ["cross_everything"]}, "tasks"),
        ({"methods": ["tl", "PCA"]}, "methods"),
        ({"contexts": {"tools": ["golden-spoon"]}}, "tools"),
        ({"dataset": {"source": "features", "path": None}}, "path"),
        ({"dataset": {"source": "download", "url": "http://x/y.zip", "sha256": "abc"}}, "sha256"),
        ({"tl": {"epochs": 1.5}}, "epochs"),
        ({"tl": {"early_exit": False}}, "early_exit"),  # what YAML makes of an unquoted `off`
        ({"bench": {"early_exit": {"threads": []}}}, "threads"),
        ({"surprise": 1}, "surprise"),
        ({"classifiers": ["mlp", "SVM-RBF"]}, "classifiers"),
        ({"fusion": ["uniform"]}, "fusion"),
        ({"knn": {"n_neighbors": 0}}, "n_neighbors"),
    ],
)
def test_schema_rejects_bad_values_naming_the_key(overlay, key):
    with pytest.raises(ConfigError, match=key):
        validate_config(load_config(overlay))


def test_plan_rejects_more_shared_objects_than_exist():
    config = load_config(
        {"contexts": {"objects": ["salt", "water", "wheat", "empty"]}, "protocol": {"shared_objects": 4}}
    )
    validate_config(config)
    with pytest.raises(ConfigError, match="protocol.shared_objects = 4 must leave at least 2 of the 4 objects"):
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
    from tooltransfer.evaluation import classify, fuse
    from tooltransfer.plan import load_schema

    props = load_schema()["properties"]
    assert props["classifiers"]["items"]["enum"] == list(classify.KINDS)
    assert props["fusion"]["items"]["enum"] == list(fuse.RULES)
    from tooltransfer.evaluation.variants import resolve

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
    assert set(align) == {"protocol", "tl", "kema", "methods", "arithmetic"}
    assert not {"transfer_rows", "augment_baselines", "augment_transfer"} & set(align["protocol"])
    assert "variants" not in align["kema"]
    cls = classify_config(config)
    assert {"mlp", "svm", "knn", "dt", "rf", "ab", "gn", "classifiers", "fusion"} <= set(cls)
    assert cls["tl"] == {"device": config["tl"]["device"]} and set(cls["kema"]) == {"variants"}
    # a classifier setting is no part of the alignment's config, and the reverse
    changed = load_config({"mlp": {"epochs": 7}, "classifiers": ["knn"]})
    assert align_config(changed) == align
    assert classify_config(load_config({"tl": {"epochs": 3}})) == cls
    # each method's alignment reads its own part: one method's options change no other's
    tl, kema = align_config(config, ["tl"]), align_config(config, ["kema"])
    assert set(tl) == {"protocol", "tl", "methods", "arithmetic"} and set(kema) == {
        "protocol",
        "kema",
        "methods",
        "arithmetic",
    }
    assert align_config(load_config({"kema": {"mu": 0.25}}), ["tl"]) == tl
    assert align_config(load_config({"tl": {"epochs": 3}}), ["kema"]) == kema
    assert align_config(load_config({"methods": ["tl", "kema", "coral"]}), ["tl"]) == tl
    assert align_config(load_config({"tl": {"epochs": 3}}), ["tl"]) != tl


# ------------------------------------------------------------- typed command-line values
def test_command_line_strings_take_the_schema_types():
    from tooltransfer.overrides import typed_config

    config = load_config(
        {
            "protocol": {"repeats": "3", "augment_ddof": "1"},
            "tl": {
                "epochs": "5",
                "lr": "1e-4",
                "margin": "2",
                "redraw_each_epoch": "true",
                "per_context": "False",
                "hidden": ["32", "16"],
            },
            "kema": {"mu": "0.25"},
            "contexts": {"objects": "null", "tools": ["metal-scissor"]},
            "dataset": {"path": "null", "sha256": "0" * 64},
            "features": {"overrides": {"metal-scissor_6-poke": {"time_bins": "20"}}},
        }
    )
    typed = typed_config(config)
    assert typed["protocol"]["repeats"] == 3 and type(typed["protocol"]["repeats"]) is int
    assert typed["protocol"]["augment_ddof"] == 1  # an enum of numbers
    assert typed["tl"]["epochs"] == 5 and typed["tl"]["lr"] == 1e-4 and typed["tl"]["margin"] == 2
    assert typed["tl"]["redraw_each_epoch"] is True and typed["tl"]["per_context"] is False
    assert typed["tl"]["hidden"] == [32, 16] and typed["kema"]["mu"] == 0.25
    assert typed["contexts"]["objects"] is None  # null is allowed there, a string is not
    assert typed["dataset"]["path"] == "null"  # a string is allowed there: kept
    assert typed["dataset"]["sha256"] == "0" * 64 and typed["contexts"]["tools"] == ["metal-scissor"]
    assert typed["features"]["overrides"]["metal-scissor_6-poke"]["time_bins"] == 20
    assert config["protocol"]["repeats"] == "3"  # the input is not changed
    validate_config(typed)


@pytest.mark.parametrize(
    "overlay, message",
    [
        ({"protocol": {"repeats": "ten"}}, "config protocol.repeats: 'ten' is not of type 'integer'"),
        ({"tl": {"epochs": "1.5"}}, "config tl.epochs: '1.5' is not of type 'integer'"),
        ({"tl": {"per_context": "maybe"}}, "config tl.per_context: 'maybe' is not of type 'boolean'"),
    ],
)
def test_command_line_strings_that_do_not_parse_still_name_the_key(overlay, message):
    from tooltransfer.overrides import typed_config
    from tooltransfer.plan import validate_config

    with pytest.raises(ConfigError) as err:
        validate_config(typed_config(load_config(overlay)))
    assert str(err.value) == message


def _dry_run(tmp_path, *config_args):

    from conftest import snakemake_command

    cmd = [*snakemake_command(tmp_path), "-n", "--config", *config_args]
    return run_process(cmd, capture_output=True, text=True)


def test_nested_config_overrides_on_the_command_line(tmp_path):
    res = _dry_run(tmp_path, "protocol={repeats: 3}", "tl={epochs: 5}")
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert "align_projection" in res.stdout
    # the typed value reaches the plan (and the rest of protocol is kept: merged, not replaced)
    res = _dry_run(tmp_path, "protocol={folds: 20}")
    assert res.returncode != 0
    assert "protocol.folds = 20 exceeds simulation.trials = 10" in res.stdout + res.stderr


def test_the_schema_and_the_wildcards_take_the_dataset_names_from_the_vocabulary():
    import re

    from tooltransfer import vocabulary
    from tooltransfer.plan import load_schema

    defs = load_schema()["$defs"]
    assert defs["tool"]["enum"] == list(vocabulary.TOOLS) and defs["object"]["enum"] == list(vocabulary.OBJECTS)
    context = re.compile(defs["context"]["pattern"])
    assert all(context.match(c) for c in vocabulary.contexts(vocabulary.TOOLS, vocabulary.BEHAVIORS))
    assert not context.match("golden-spoon_2-stirring-slow") and not context.match("metal-whisk_7-shake")
    common = (ROOT / "workflow" / "rules" / "common.smk").read_text()
    assert "tool=vocabulary.one_of(vocabulary.TOOLS)" in common and "source=vocabulary.CONTEXT_PATTERN" in common


def test_the_checks_do_not_import_the_planner():
    """plan imports validate; validate (and the error they share) never import plan."""
    import sys

    code = "import sys, tooltransfer.validate, tooltransfer.errors; sys.exit('tooltransfer.plan' in sys.modules)"
    assert run_process([sys.executable, "-c", code]).returncode == 0
    from tooltransfer import errors, plan

    assert plan.ConfigError is errors.ConfigError


def test_the_former_layout_alias_is_retired():
    import importlib.util

    assert importlib.util.find_spec("tooltransfer.layout") is None
