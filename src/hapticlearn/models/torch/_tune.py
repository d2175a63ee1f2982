"""Hyperparameter search with Optuna (in place of the Hyperopt of paper 003).

:data:`TABLE_I_SPACES` is Table I of Kerzel et al. 2019 as ready search spaces. :func:`tune` runs a TPE
study whose objective is the best validation loss of the estimator's own early-stopping split, which is
drawn from the training *objects* when ``groups`` is given (a group-aware inner split); the per-epoch
validation loss is reported to Optuna so that the median pruner stops hopeless trials. The study lives in
a local SQLite file by default (``load_if_exists=True``), so an interrupted search resumes where it stopped.

Deviation: Table I's "filter size 32-256" (beside the number of filters and the kernel sizes) has no
counterpart in a one-convolution CNN and is left out.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import clone
from skorch.callbacks import Callback

from ...utils import logger

__all__ = ["TABLE_I_SPACES", "tune", "suggest_params"]

# name -> (kind, low, high); "int2"/"float2" suggest a pair (two layers or two kernel axes)
TABLE_I_SPACES: dict[str, dict[str, tuple]] = {
    "NicoCNNClassifier": {
        "batch_size": ("int", 8, 128),
        "n_filters": ("int", 16, 256),
        "kernel_size": ("int2", 1, 8),
        "n_dense": ("int", 16, 256),
    },
    "NicoLSTMClassifier": {"batch_size": ("int", 8, 128), "n_units": ("int", 8, 64)},
    "NicoMLPClassifier": {
        "batch_size": ("int", 8, 128),
        "dropout": ("float2", 0.001, 0.999),
        "n_units": ("int2", 8, 1024),
    },
}


def suggest_params(trial, space: dict[str, tuple]) -> dict[str, Any]:
    """Draw one configuration of ``space`` from an Optuna ``trial``."""
    params: dict[str, Any] = {}
    for name, spec in space.items():
        kind, low, high = spec[0], spec[1], spec[2]
        if kind == "int":
            params[name] = trial.suggest_int(name, int(low), int(high))
        elif kind == "float":
            params[name] = trial.suggest_float(
                name, float(low), float(high), log=bool(spec[3]) if len(spec) > 3 else False
            )
        elif kind == "log":
            params[name] = trial.suggest_float(name, float(low), float(high), log=True)
        elif kind == "int2":
            params[name] = (
                trial.suggest_int(f"{name}_0", int(low), int(high)),
                trial.suggest_int(f"{name}_1", int(low), int(high)),
            )
        elif kind == "float2":
            params[name] = (
                trial.suggest_float(f"{name}_0", float(low), float(high)),
                trial.suggest_float(f"{name}_1", float(low), float(high)),
            )
        elif kind == "categorical":
            params[name] = trial.suggest_categorical(name, list(spec[1]))
        else:
            raise ValueError(f"unknown kind {kind!r} for {name!r} (int, float, log, int2, float2, categorical)")
    return params


class _PruningCallback(Callback):
    """skorch callback: report the epoch's validation loss to Optuna and stop a pruned trial."""

    def __init__(self, trial):
        self.trial = trial

    def on_epoch_end(self, net, **kwargs):
        import optuna

        loss = net.history[-1].get("valid_loss")
        if loss is None:
            return
        epoch = len(net.history)
        self.trial.report(float(loss), step=epoch)
        if self.trial.should_prune():
            raise optuna.TrialPruned(f"pruned at epoch {epoch} (valid_loss {loss:.4f})")


def tune(
    estimator,
    X,
    y,
    *,
    groups=None,
    space: str | dict | None = "table1",
    n_trials: int = 20,
    timeout: float | None = None,
    storage: str | Path | None = "hapticlearn_tune.db",
    study_name: str | None = None,
    random_state: int | None = 0,
):
    """Search ``space`` for ``estimator`` on ``(X, y)``; returns the Optuna study (``study.best_params``).

    Parameters
    ----------
    estimator : TorchClassifier
        Template; every trial fits a clone with the drawn parameters. Its ``validation_fraction`` (> 0)
        sets the inner split and ``patience`` its early stopping.
    groups : array-like, optional
        Object id of every case: the inner validation split holds out whole objects.
    space : "table1", dict or None
        ``"table1"`` takes :data:`TABLE_I_SPACES` for the estimator's class; a dict maps parameter names to
        ``(kind, low, high)`` (see :func:`suggest_params`).
    storage : str, path or None
        SQLite file (or any Optuna storage URL) holding the study; ``None`` keeps it in memory.
    """
    import optuna

    if not estimator.validation_fraction:
        raise ValueError("tune needs estimator.validation_fraction > 0 (the inner validation split)")
    if space == "table1":
        name = type(estimator).__name__
        if name not in TABLE_I_SPACES:
            raise ValueError(f"Table I of paper 003 has no space for {name}; pass space=dict(...)")
        space = TABLE_I_SPACES[name]
    if not isinstance(space, dict) or not space:
        raise ValueError("space must be 'table1' or a non-empty dict of parameter specs")
    url = None
    if storage is not None:
        storage = str(storage)
        url = storage if "://" in storage else f"sqlite:///{Path(storage).resolve()}"
    study = optuna.create_study(
        study_name=study_name or f"{type(estimator).__name__}-search",
        storage=url,
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=random_state),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=2),
    )

    def objective(trial):
        params = suggest_params(trial, space)
        callbacks = [*(estimator.callbacks or []), ("optuna_pruning", _PruningCallback(trial))]
        est = clone(estimator).set_params(**params, callbacks=callbacks)
        est.fit(X, y, groups=groups)
        losses = [row["valid_loss"] for row in est.history_ if "valid_loss" in row]
        best = float(np.min(losses)) if losses else math.inf
        trial.set_user_attr("n_epochs", est.n_epochs_)
        return best

    done = len([t for t in study.trials if t.state.is_finished()])
    remaining = max(0, n_trials - done)
    if done:
        logger.info("resuming study %s: %d trial(s) done, %d to go", study.study_name, done, remaining)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if remaining:
        study.optimize(objective, n_trials=remaining, timeout=timeout, catch=())
    return study
