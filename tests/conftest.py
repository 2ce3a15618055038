import copy
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def load_config(*overlays):
    """The default config with overlay dicts merged in (as Snakemake merges --configfile)."""
    with open(ROOT / "config" / "config.yaml") as f:
        config = yaml.safe_load(f)
    for overlay in overlays:
        merge(config, copy.deepcopy(overlay))
    return config


def merge(base, overlay):
    for k, v in overlay.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            merge(base[k], v)
        else:
            base[k] = v
    return base


@pytest.fixture
def config():
    return load_config()
