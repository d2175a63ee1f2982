"""``hapticlearn tune CONFIG.yaml`` and ``hapticlearn export MODEL --format onnx`` (the ``torch`` extra)."""

from __future__ import annotations

import pickle
import zipfile
from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer

from ._util import AsJson, Overwrite, console, fail, new_table, print_json

#: The fields of a tune config, and the most Optuna trials one may ask for.
_TUNE_KEYS = {"estimator", "params", "space", "data", "n_trials", "timeout", "storage", "study_name", "random_state"}
MAX_TUNE_TRIALS = 10_000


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


def tune_from_config(config_path: Path) -> dict[str, Any]:
    """Run the search a YAML file describes; returns the best trial as a dict.

    Keys: ``estimator`` (a class name of :data:`hapticlearn.models.torch.ESTIMATORS`), ``params``,
    ``space`` (``table1`` or a mapping name -> [kind, low, high]), ``data``, ``n_trials``, ``timeout``,
    ``storage`` (SQLite file, default beside the config), ``study_name``, ``random_state``.
    """
    from ..evaluation._runner import check_param_sizes
    from ..models.torch import ESTIMATORS, tune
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
    estimator = ESTIMATORS[name](**params)
    space = config.get("space", "table1")
    if isinstance(space, dict):
        space = {k: tuple(v) for k, v in space.items()}
    X, y, groups = _load_tune_data(config.get("data") or {})
    storage = config.get("storage", str(Path(config_path).with_suffix(".db")))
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
        random_state=config.get("random_state", 0),
    )
    best = study.best_trial
    return {
        "study": study.study_name,
        "storage": storage,
        "n_trials": len(study.trials),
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
        overwrite: Overwrite = False,
        as_json: AsJson = False,
    ) -> None:
        """Search hyperparameters with Optuna; the study resumes from its SQLite file."""
        from ..utils import write_json

        if not config.is_file():
            fail(f"config file {config} not found")
        if out is not None and out.exists() and not overwrite:
            fail(f"{out} exists; pass --overwrite to replace it")
        try:
            result = tune_from_config(config)
        except ImportError as err:
            fail(f"{err}; install the 'torch' and 'hpo' extras")
        except (ValueError, KeyError, FileNotFoundError) as err:
            fail(str(err))
        if out is not None:
            write_json(out, result, overwrite=overwrite)
        if as_json:
            print_json(result)
            return
        title = f"study {result['study']}: best of {result['n_trials']} trials (objective {result['best_value']:.4g})"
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
