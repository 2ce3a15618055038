import copy
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def snakemake_command(workdir, *configfiles, root=ROOT) -> list[str]:
    """Snakemake on this workflow in ``workdir``: config/config.yaml with ``configfiles`` layered on."""
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(Path(root) / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(Path(root) / "config" / "config.yaml"),
        *map(str, configfiles),
    ]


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
