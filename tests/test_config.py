import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from conftest import ROOT, load_config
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
        ({"tl": {"early_exit": False}}, "early_exit"),  # what YAML makes of an unquoted `off`
        ({"bench": {"early_exit": {"threads": []}}}, "threads"),
        ({"surprise": 1}, "surprise"),
    ],
)
def test_schema_rejects_bad_values_naming_the_key(overlay, key):
    with pytest.raises(WorkflowError, match=key):
        validate(load_config(overlay), SCHEMA)


def test_plan_rejects_more_shared_objects_than_exist():
    config = load_config({"contexts": {"objects": ["salt", "water", "wheat", "empty"]},
                          "protocol": {"shared_objects": 4}})
    validate(config, SCHEMA)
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
