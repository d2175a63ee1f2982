"""``hapticlearn tune CONFIG.yaml`` and ``hapticlearn export MODEL --format onnx`` (the ``torch`` extra)."""

from __future__ import annotations

import pickle
import zipfile
from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer

from ._util import AsJson, Overwrite, console, fail, new_table, print_json

#: The fields of a tune config, the most Optuna trials one may ask for, and the most workers one command starts.
_TUNE_KEYS = {"estimator", "params", "space", "data", "n_trials", "timeout", "storage", "study_name", "random_state",
              "n_workers", "heartbeat_interval", "grace_period", "max_retry"}
MAX_TUNE_TRIALS = 10_000
MAX_TUNE_WORKERS = 256


def _load_tune_data(spec: dict[str, Any]):
    """``data: {file: arrays.npz}`` (keys X, y, optional groups) or ``data: {preset: nico, size: tiny}``."""
    import numpy as np

    if not isinstance(spec, dict):
        raise ValueError(f"data must be a mapping, got {spec!r}")
    if "file" in spec:
        path = Path(str(spec["file"]))
        try:
            with np.load(path, allow_pickle=False) as arrays:
                missing = [k for k in ("X", "y") if k not in arrays]
                if missing:
                    raise ValueError(f"data.file {path}: arrays {missing} are missing; it holds {sorted(arrays)}")
                return arrays["X"], arrays["y"], arrays["groups"] if "groups" in arrays else None
        except (OSError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile) as err:
            if isinstance(err, FileNotFoundError):
                raise FileNotFoundError(f"data.file {path} not found") from None
            raise ValueError(f"data.file {path}: not an .npz of arrays ({type(err).__name__})") from None
    if spec.get("preset") == "nico":
        from ..reproductions._neural_data import load_nico_arrays

        loaded = load_nico_arrays(spec.get("size", "tiny"), random_state=int(spec.get("random_state", 0)))
        return loaded["X"], loaded["y"], None
    raise ValueError("data must give 'file: PATH.npz' (X, y, groups) or 'preset: nico'")


def _check_count(config_path: Path, name: str, value: Any, low: int, high: int | None = None) -> None:
    """Refuse a config count that is not an integer in ``[low, high]``, naming the file and the field."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
        limit = f"from {low} to {high:,}" if high is not None else f">= {low}"
        raise ValueError(f"{config_path}: {name} must be an integer {limit}, got {value!r}")


def tune_from_config(
    config_path: Path,
    *,
    storage: str | None = None,
    n_workers: int | None = None,
    random_state: int | None = None,
) -> dict[str, Any]:
    """Run the search a YAML file describes; returns the best trial as a dict.

    Keys: ``estimator`` (a class name of :data:`hapticlearn.models.torch.ESTIMATORS`), ``params``,
    ``space`` (``table1`` or a mapping name -> [kind, low, high]), ``data``, ``n_trials``, ``timeout``,
    ``storage`` (SQLite file, default beside the config, or a ``postgresql://`` URL), ``study_name``,
    ``random_state``, ``n_workers`` (worker processes), ``heartbeat_interval``, ``grace_period`` (seconds)
    and ``max_retry`` (of a dead worker's trial). ``storage``, ``n_workers`` and ``random_state`` given
    here (the command's options) win over the file's.
    """
    from ..evaluation._runner import check_param_sizes
    from ..models.torch import ESTIMATORS, tune
    from ..models.torch._tune import _redact
    from ..utils._yaml import load_yaml

    config = load_yaml(config_path) or {}
    if not isinstance(config, dict):
        raise ValueError(f"{config_path}: a tune config is a mapping, got {type(config).__name__}")
    unknown = sorted(set(config) - _TUNE_KEYS)
    if unknown:
        raise ValueError(f"{config_path}: unknown field(s) {unknown}; known: {sorted(_TUNE_KEYS)}")
    name = config.get("estimator")
    if name not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {sorted(ESTIMATORS)}, got {name!r}")
    params = config.get("params") or {}
    if not isinstance(params, dict):
        raise ValueError(f"{config_path}: params must be a mapping, got {params!r}")
    known = set(ESTIMATORS[name]().get_params(deep=False))
    bad = sorted(k for k in params if k not in known and "__" not in k)  # module__x, optimizer__y: skorch routes them
    if bad:
        raise ValueError(f"{config_path}: unknown params {bad} of {name}; known: {sorted(known)}")
    check_param_sizes(params, "params")
    n_trials = config.get("n_trials", 20)
    if isinstance(n_trials, bool) or not isinstance(n_trials, int) or not 1 <= n_trials <= MAX_TUNE_TRIALS:
        raise ValueError(f"n_trials must be an integer from 1 to {MAX_TUNE_TRIALS:,}, got {n_trials!r}")
    n_workers = config.get("n_workers", 1) if n_workers is None else n_workers
    _check_count(config_path, "n_workers", n_workers, 1, MAX_TUNE_WORKERS)
    heartbeat_interval = config.get("heartbeat_interval", 60)
    _check_count(config_path, "heartbeat_interval", heartbeat_interval, 1)
    grace_period = config.get("grace_period")
    if grace_period is not None:
        _check_count(config_path, "grace_period", grace_period, 1)
    max_retry = config.get("max_retry", 3)
    if max_retry is not None:
        _check_count(config_path, "max_retry", max_retry, 0)
    estimator = ESTIMATORS[name](**params)
    space = config.get("space", "table1")
    if isinstance(space, dict):
        space = {k: tuple(v) for k, v in space.items()}
    X, y, groups = _load_tune_data(config.get("data") or {})
    storage = storage or config.get("storage") or str(Path(config_path).with_suffix(".db"))
    study = tune(
        estimator,
        X,
        y,
        groups=groups,
        space=space,
        n_trials=n_trials,
        timeout=config.get("timeout"),
        storage=storage,
        study_name=config.get("study_name"),
        random_state=config.get("random_state", 0) if random_state is None else random_state,
        n_workers=n_workers,
        heartbeat_interval=heartbeat_interval,
        grace_period=grace_period,
        max_retry=max_retry,
    )
    states = [t.state.name for t in study.get_trials(deepcopy=False)]
    best = study.best_trial
    return {
        "study": study.study_name,
        "storage": _redact(str(storage)),
        "n_trials": states.count("COMPLETE") + states.count("PRUNED"),
        "n_pruned": states.count("PRUNED"),
        "n_failed": states.count("FAIL"),
        "n_workers": n_workers,
        "best_value": best.value,
        "best_params": best.params,
    }


class ExportFormat(str, Enum):
    """What ``export`` writes."""

    onnx = "onnx"


def register(app: typer.Typer) -> None:
    @app.command("tune")
    def tune_cli(
        config: Annotated[Path, typer.Argument(help="Search YAML (estimator, params, space, data, n_trials).")],
        out: Annotated[
            Path | None, typer.Option("--out", "-o", help="Also write the best trial to this JSON file.")
        ] = None,
        storage: Annotated[
            str | None,
            typer.Option("--storage", help="Study storage: a SQLite file (default CONFIG.db) or an RDB URL "
                         "such as postgresql://user:password@host:5432/db that other workers and machines join."),
        ] = None,
        n_workers: Annotated[
            int | None,
            typer.Option("--n-workers", "-w", min=1, max=MAX_TUNE_WORKERS,
                         help="Worker processes started here, each joining the study (default: the config's, 1)."),
        ] = None,
        random_state: Annotated[
            int | None,
            typer.Option("--random-state", help="Study seed (default: the config's, 0); give each machine "
                         "that joins one study its own."),
        ] = None,
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Search hyperparameters with Optuna; rerunning the command resumes the study from its storage."""
        from ..utils import write_json

        if not config.is_file():
            fail(f"config file {config} not found")
        if out is not None and out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        try:
            result = tune_from_config(config, storage=storage, n_workers=n_workers, random_state=random_state)
        except ImportError as err:
            fail(f"{err}; install the 'torch' and 'hpo' extras")
        except (ValueError, KeyError, FileNotFoundError) as err:
            fail(str(err))
        if out is not None:
            write_json(out, result, overwrite=overwrite)
        if as_json:
            print_json(result)
            return
        failed = f", {result['n_failed']} failed" if result["n_failed"] else ""
        title = (f"study {result['study']}: best of {result['n_trials']} trials{failed} "
                 f"(objective {result['best_value']:.4g})")
        table = new_table("parameter", "best value", title=title, title_justify="left")
        for key, value in result["best_params"].items():
            table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
        console.print(table)
        console.print(f"study stored in {result['storage']}" + (f"; best trial written to {out}" if out else ""),
                      highlight=False)

    @app.command("export")
    def export_cli(
        model: Annotated[Path, typer.Argument(help="Model folder written by save_model (config.json, weights.pt).")],
        format: Annotated[ExportFormat, typer.Option("--format", "-f", help="Export format.")] = ExportFormat.onnx,
        out: Annotated[Path | None, typer.Option("--out", "-o", help="Output file (default MODEL.onnx).")] = None,
        overwrite: Overwrite = False,
    ) -> None:
        """Export a saved torch model for inference (ONNX, run with onnxruntime)."""
        if not (model / "config.json").is_file():
            fail(f"{model} is not a saved model folder (no config.json)")
        try:
            from ..models.torch import export_onnx, load_model

            path = export_onnx(load_model(model), out or model.with_suffix(".onnx"), overwrite=overwrite)
        except ImportError as err:
            fail(f"{err}; install the 'torch' and 'export' extras")
        except (ValueError, FileExistsError) as err:
            fail(str(err))
        console.print(f"wrote {path}")
