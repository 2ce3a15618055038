"""The protocol's parameters (docs/protocol.md): :class:`ProtocolParams`, every knob of the
protocol, with the decisions a variant sets (``protocol.variant`` and the keys it sets,
:mod:`tooltransfer.evaluation.variants`); the baselines' condition names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import classify, variants

BASELINES = ("baseline1", "baseline2")
AUGMENTED = -1  # the trial number recorded for an augmented row


# config (section, key) -> ProtocolParams field, for the decisions a variant sets
_DECISION_FIELDS = {
    ("protocol", "object_splits"): "object_splits",
    ("protocol", "trial_fold"): "trial_fold",
    ("protocol", "augment_source"): "augment_source",
    ("protocol", "transfer_rows"): "transfer_rows",
    ("protocol", "augment_baselines"): "augment_baselines",
    ("protocol", "augment_transfer"): "augment_transfer",
    ("mlp", "standardize"): "mlp_standardize",
    ("svm", "standardize"): "svm_standardize",
    ("svm", "train_accuracy"): "svm_train_accuracy",
    ("kema", "sigma_mean"): "kema_sigma_mean",
}


@dataclass
class ProtocolParams:
    """Every knob of the protocol; the defaults are the ``released`` variant's."""

    repeats: int = 10
    seed: int = 0
    shared_objects: int = 10
    folds: int = 5
    augment_trials: int = 10
    augment_ddof: int = 0
    variant: str = "released"
    #: released (the authors' ten folds, repeat r = fold r) | seeded (drawn per projection)
    object_splits: str = "released"
    #: per_modality (released: each modality of a repeat draws its own trial fold) | per_repeat
    trial_fold: str = "per_modality"
    #: source objects augmented in the alignment data: novel (released) | all
    augment_source: str = "novel"
    #: transfer classifier rows: alignment (every source row of the novel objects that entered
    #: the alignment, augmented ones included) | train_trials (their 8 training trials)
    transfer_rows: str = "alignment"
    #: augment the baselines' / the transfer classifier's training rows from their own rows
    augment_baselines: bool = False
    augment_transfer: bool = False
    mlp_standardize: bool = False
    svm_standardize: bool = False
    svm_train_accuracy: str = "proba"
    kema_sigma_mean: str = "pairs"
    kema_variants: tuple = ("faithful", "aligned")
    tl: dict = field(default_factory=dict)
    kema: dict = field(default_factory=dict)
    #: plug-in methods: name -> "FILE.py:OBJECT" or "MODULE:OBJECT"; options per method name
    plugins: dict = field(default_factory=dict)
    method_params: dict = field(default_factory=dict)
    mlp: dict = field(default_factory=dict)
    svm: dict = field(default_factory=dict)
    #: settings of the harness's other classifiers, as ``<section>_<key>`` (knn, dt, rf, ab, gn)
    sklearn: dict = field(default_factory=dict)

    @classmethod
    def for_variant(cls, variant: str, **kwargs) -> ProtocolParams:
        """Parameters with every decision of ``variant`` (keyword arguments override)."""
        chosen = variants.decisions(variant)
        decided = {f: chosen[f"{s}.{k}"] for (s, k), f in _DECISION_FIELDS.items()}
        return cls(**{"variant": variant, **decided, **kwargs})

    @classmethod
    def from_config(cls, config: dict) -> ProtocolParams:
        """Protocol parameters from the workflow's (validated) config, or the part of it a step uses.

        Decisions left null take the value of ``protocol.variant``.
        """
        config = variants.resolve(config)
        p = config["protocol"]
        tl = dict(config.get("tl", {}))
        if "hidden" in tl:
            tl["hidden"] = tuple(tl["hidden"])
        decided = {f: config[s][k] for (s, k), f in _DECISION_FIELDS.items()}
        kema_opts = {k: v for k, v in config.get("kema", {}).items() if k not in ("variants", "sigma_mean")}
        own = {"standardize", "train_accuracy"}
        return cls(
            repeats=p["repeats"],
            seed=p["seed"],
            shared_objects=p["shared_objects"],
            folds=p["folds"],
            augment_trials=p["augment_trials"],
            augment_ddof=p["augment_ddof"],
            variant=p["variant"],
            kema_variants=tuple(config.get("kema", {}).get("variants", ("faithful", "aligned"))),
            tl=tl,
            kema=kema_opts,
            plugins=dict(config.get("plugins") or {}),
            method_params={k: dict(v) for k, v in (config.get("method_params") or {}).items()},
            mlp={f"mlp_{k}": v for k, v in config.get("mlp", {}).items() if k not in own},
            svm={f"svm_{k}": v for k, v in config.get("svm", {}).items() if k not in own},
            sklearn={
                f"{sec}_{k}": v
                for sec in classify.SECTIONS
                if sec not in ("mlp", "svm")
                for k, v in config.get(sec, {}).items()
            },
            **decided,
        )

    def decisions(self) -> dict:
        """The variant and every decision, as recorded in a projection's result."""
        out = {"variant": self.variant}
        out.update({f"{s}.{k}": getattr(self, f) for (s, k), f in _DECISION_FIELDS.items()})
        out["kema.variants"] = list(self.kema_variants)
        return out
