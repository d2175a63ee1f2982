"""Hyperparameter search with Optuna (in place of the Hyperopt of paper 003).

:data:`TABLE_I_SPACES` is Table I of Kerzel et al. 2019 as ready search spaces. :func:`tune` runs a TPE
study whose objective is the best validation loss of the estimator's own early-stopping split, which is
drawn from the training *objects* when ``groups`` is given (a group-aware inner split); the per-epoch
validation loss is reported to Optuna so that the median pruner stops hopeless trials.

The study lives in Optuna's RDB storage: a local SQLite file by default, or a PostgreSQL server
(``postgresql://...``) that several worker processes, on one machine or many, join at once
(``load_if_exists``). Together they run ``n_trials`` finished (complete or pruned) trials, whatever the
number of workers, and rerunning the same search resumes it. Every trial beats a heartbeat into the storage:
a trial whose worker died (``SIGKILL``, a lost machine) is marked ``FAIL`` once its heartbeat is older than
the grace period and re-queued with the same parameters for a live worker (Optuna's
``RetryHeartbeatStaleTrialCallback``), so no trial is lost. See ``docs/distributed-tuning.md``.

Deviation: Table I's "filter size 32-256" (beside the number of filters and the kernel sizes) has no
counterpart in a one-convolution CNN and is left out.
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import os
import re
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import clone
from skorch.callbacks import Callback

from ...utils import logger

__all__ = ["TABLE_I_SPACES", "tune", "suggest_params", "storage_url", "make_storage", "worker_seeds"]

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


# ----------------------------------------------------------------------------- storage
#: Trial states that count towards ``n_trials`` once finished, and those that hold a place while in flight.
_DONE = ("COMPLETE", "PRUNED")
_LIVE = ("RUNNING", "WAITING")


def storage_url(storage: str | Path | None) -> str | None:
    """The Optuna storage URL of ``storage``: a URL (``scheme://``) as given, a plain path as SQLite.

    A bare ``postgresql://`` (or ``postgres://``) URL gets the ``psycopg2`` driver of the ``hpo`` extra when
    psycopg 3 (SQLAlchemy 2.1's default for that scheme) is not installed.
    """
    if storage is None:
        return None
    storage = str(storage)
    if "://" not in storage:
        return f"sqlite:///{Path(storage).resolve()}"
    scheme, rest = storage.split("://", 1)
    if scheme in ("postgresql", "postgres") and not _has_module("psycopg") and _has_module("psycopg2"):
        return f"postgresql+psycopg2://{rest}"
    return storage


def _has_module(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


def _redact(url: str) -> str:
    """``url`` with its password hidden, for messages and logs."""
    return re.sub(r"(://[^:/@]+:)[^@/]*@", r"\1***@", url)


def make_storage(
    storage: str | Path,
    *,
    heartbeat_interval: int = 60,
    grace_period: int | None = None,
    max_retry: int | None = 3,
):
    """An Optuna ``RDBStorage`` for ``storage`` with heartbeats and retry of the trials of dead workers.

    A trial whose heartbeat is older than ``grace_period`` seconds (default ``2 * heartbeat_interval``) is
    marked ``FAIL`` by the next worker that looks, and re-queued with its parameters up to ``max_retry``
    times (``None``: without limit). A bad URL, a missing driver or an unreachable server raise a
    ``ValueError`` of one line naming the storage (password hidden).
    """
    import optuna
    import sqlalchemy.exc

    for name, value in (("heartbeat_interval", heartbeat_interval), ("grace_period", grace_period)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise ValueError(f"{name} must be a whole number of seconds >= 1, got {value!r}")
    url = storage_url(storage)
    shown = _redact(url)
    # SQLite serialises writers: wait for the lock instead of failing at once when workers write together.
    engine_kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {}
    if url.startswith("sqlite:///") and not Path(url[len("sqlite:///"):]).parent.is_dir():
        raise ValueError(f"storage {shown}: folder {Path(url[len('sqlite:///'):]).parent} does not exist")
    try:
        for attempt in range(5):
            try:
                with _quiet_experimental():
                    return optuna.storages.RDBStorage(
                        url,
                        engine_kwargs=engine_kwargs,
                        heartbeat_interval=heartbeat_interval,
                        grace_period=grace_period,
                        heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(
                            max_retry=max_retry
                        ),
                    )
            except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
                # workers (or machines) that open a fresh database at once race to create Optuna's tables;
                # the loser finds them made a moment later
                if attempt == 4:
                    raise
                time.sleep(0.2 * (attempt + 1))
    except ImportError as err:
        cause = err.__cause__ or err
        raise ValueError(
            f"storage {shown}: no database driver for this URL ({cause}); for PostgreSQL install "
            "psycopg2-binary (the 'hpo' extra)"
        ) from None
    except sqlalchemy.exc.ArgumentError as err:  # unparsable URL, unknown dialect
        raise ValueError(f"storage {shown}: not a valid database URL ({_first_line(err)})") from None
    except sqlalchemy.exc.OperationalError as err:  # server down, wrong port, bad credentials, unwritable file
        raise ValueError(f"storage {shown}: cannot connect ({_first_line(err.orig or err)})") from None
    except sqlalchemy.exc.SQLAlchemyError as err:
        raise ValueError(f"storage {shown}: {type(err).__name__}: {_first_line(err)}") from None


def _first_line(err: BaseException) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return lines[0] if lines else type(err).__name__


class _quiet_experimental:
    """Silence Optuna's ExperimentalWarning for the heartbeat arguments (stable since 2.9)."""

    def __enter__(self):
        import warnings

        import optuna

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return self

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)


def worker_seeds(random_state: int | None, n_workers: int, *, n_existing: int = 0) -> list[int | None]:
    """The TPE sampler seed of each worker, derived from the study seed and the trials already stored.

    A new study with one worker keeps ``random_state`` itself (same seed, same study). Otherwise the seeds
    are drawn from ``numpy.random.SeedSequence([random_state, n_existing])``: distinct per worker, and a
    resumed study (or a machine joining a running one) does not replay the random draws of its first
    trials. With several workers which one takes which trial depends on scheduling, so the order of the
    trials (and possibly the best one) differs from run to run.
    """
    if random_state is None:
        return [None] * n_workers
    if n_workers == 1 and n_existing == 0:
        return [int(random_state)]
    root = np.random.SeedSequence([int(random_state), int(n_existing)])
    return [int(child.generate_state(1)[0]) for child in root.spawn(n_workers)]


# ----------------------------------------------------------------------------- workers
class _SurplusTrial(Exception):
    """Raised by a trial that a race made one too many (``n_trials`` were already done or in flight)."""


class _SurplusLogFilter(logging.Filter):
    """Drop Optuna's two warnings (the error with its traceback, then the value) about a surplus trial."""

    def __init__(self):
        super().__init__()
        self.numbers: set[int] = set()

    def filter(self, record) -> bool:
        message = record.getMessage()
        match = re.match(r"Trial (\d+) failed", message)
        if match is None:
            return True
        if "_SurplusTrial" in message:
            self.numbers.add(int(match.group(1)))
            return False
        return int(match.group(1)) not in self.numbers


_SURPLUS_LOG_FILTER = _SurplusLogFilter()


class _ClaimLock:
    """A lock over the study's "count the places, create a trial" step, shared by every worker of the study.

    PostgreSQL: a session advisory lock keyed by the study name (released by the server if the worker dies);
    SQLite: ``flock`` on ``FILE.lock`` beside the database (one machine). Other storages get no lock and rely on
    :func:`_claim` alone. The worker takes it before counting and the trial's objective releases it at once,
    after the storage created the trial.
    """

    def __init__(self, storage, study_name: str):
        import hashlib

        self._held = False
        self._conn = self._file = None
        url = str(storage.url)
        key = int.from_bytes(hashlib.blake2b(f"hapticlearn-tune:{study_name}".encode(), digest_size=8).digest(),
                             "big", signed=True)
        if url.startswith("postgresql"):
            self._conn = storage.engine.connect().execution_options(isolation_level="AUTOCOMMIT")
            self._sql = (f"SELECT pg_advisory_lock({key:d})", f"SELECT pg_advisory_unlock({key:d})")
        elif url.startswith("sqlite:///") and os.name == "posix":
            self._path = Path(url[len("sqlite:///"):] + ".lock")

    def acquire(self) -> None:
        if self._held:
            return
        if self._conn is not None:
            self._conn.exec_driver_sql(self._sql[0])
        elif getattr(self, "_path", None) is not None:
            import fcntl

            self._file = open(self._path, "a")  # held across calls, closed in release
            fcntl.flock(self._file, fcntl.LOCK_EX)
        self._held = True

    def release(self) -> None:
        if not self._held:
            return
        self._held = False
        if self._conn is not None:
            self._conn.exec_driver_sql(self._sql[1])
        elif self._file is not None:
            self._file.close()  # closing drops the flock
            self._file = None

    def close(self) -> None:
        self.release()
        if self._conn is not None:
            self._conn.close()
            self._conn = None


@dataclass
class _WorkerSpec:
    """Everything a worker process needs to join the study (pickled to the process).

    The estimator travels as its class and ``get_params(deep=False)`` (an unfitted skorch net does not
    unpickle with ``device="auto"``); :meth:`template` rebuilds it, as ``sklearn.base.clone`` would.
    """

    estimator_class: type
    estimator_params: dict
    X: Any
    y: Any
    groups: Any
    space: dict
    n_trials: int
    timeout: float | None
    url: str | None
    study_name: str
    seed: int | None
    heartbeat_interval: int
    grace_period: int | None
    max_retry: int | None
    n_threads: int | None = None

    def template(self):
        """A fresh unfitted copy of the estimator."""
        return clone(self.estimator_class(**self.estimator_params))


def _sampler(seed):
    import optuna

    return optuna.samplers.TPESampler(seed=seed)


def _pruner():
    import optuna

    return optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=2)


def _counts(study) -> tuple[int, int, int]:
    """(finished and counted, running, waiting) trials of ``study``."""
    done = running = waiting = 0
    for t in study.get_trials(deepcopy=False):
        name = t.state.name
        done += name in _DONE
        running += name == "RUNNING"
        waiting += name == "WAITING"
    return done, running, waiting


def _claim(trial, n_trials: int) -> None:
    """Give up ``trial`` (it fails as surplus) if the study already holds ``n_trials`` others.

    Two workers may both see a free place and both create a trial; the storage numbers them in order, so the
    newest fresh (not re-queued) running trials beyond ``n_trials`` are the surplus, whoever looks.
    """
    held = [t for t in trial.study.get_trials(deepcopy=False) if t.state.name in _DONE + _LIVE]
    excess = len(held) - n_trials
    if excess <= 0:
        return
    fresh = sorted(t.number for t in held if t.state.name == "RUNNING"
                   and not {"fixed_params", "failed_trial"} & set(t.system_attrs))  # not enqueued, not a retry
    if trial.number in fresh[-excess:]:
        trial.set_user_attr("surplus", f"not run: the study already held {n_trials} trials")
        raise _SurplusTrial(f"trial {trial.number} is one too many ({n_trials} trials held)")


def _objective(spec: _WorkerSpec, lock: _ClaimLock | None = None):
    worker = f"{socket.gethostname()}:{os.getpid()}"
    estimator = spec.template()

    def objective(trial):
        if lock is not None:
            lock.release()  # the trial exists now: the next worker may count
        _claim(trial, spec.n_trials)
        trial.set_user_attr("worker", worker)
        params = suggest_params(trial, spec.space)
        callbacks = [*(estimator.callbacks or []), ("optuna_pruning", _PruningCallback(trial))]
        est = clone(estimator).set_params(**params, callbacks=callbacks)
        est.fit(spec.X, spec.y, groups=spec.groups)
        losses = [row["valid_loss"] for row in est.history_ if "valid_loss" in row]
        trial.set_user_attr("n_epochs", est.n_epochs_)
        return float(np.min(losses)) if losses else math.inf

    return objective


def _run_worker(spec: _WorkerSpec, study=None, storage=None) -> int:
    """Join the study and run trials until it holds ``n_trials`` finished ones; returns how many this ran.

    ``study`` and ``storage`` are given when the worker runs in the calling process; a worker process loads
    the study from ``spec.url`` with its own seeded sampler. Under the study's :class:`_ClaimLock` the worker
    fails stale trials (their re-queued copies come first), counts, and takes a place if one is free. When
    every place is taken but some are still running elsewhere it waits, because a running trial whose worker
    dies comes back as waiting.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    optimize_log = logging.getLogger("optuna.study._optimize")
    if _SURPLUS_LOG_FILTER not in optimize_log.filters:
        optimize_log.addFilter(_SURPLUS_LOG_FILTER)
    if study is None:
        storage = make_storage(spec.url, heartbeat_interval=spec.heartbeat_interval,
                               grace_period=spec.grace_period, max_retry=spec.max_retry)
        study = optuna.load_study(study_name=spec.study_name, storage=storage, sampler=_sampler(spec.seed),
                                  pruner=_pruner())
    shared = storage is not None
    lock = _ClaimLock(storage, spec.study_name) if shared else None
    objective = _objective(spec, lock)
    poll = max(0.2, min(2.0, spec.heartbeat_interval / 2))
    start, n_run = time.monotonic(), 0
    try:
        while spec.timeout is None or time.monotonic() - start < spec.timeout:
            if lock is not None:
                lock.acquire()
                with _quiet_experimental():
                    optuna.storages.fail_stale_trials(study)
            done, running, waiting = _counts(study)
            if done >= spec.n_trials:
                break
            if done + running + waiting >= spec.n_trials and not waiting:
                if not shared:  # in memory: nobody else can be running
                    break
                lock.release()
                time.sleep(poll)  # the rest runs elsewhere: wait for it to finish, or to come back
                continue
            remaining = None if spec.timeout is None else max(0.0, spec.timeout - (time.monotonic() - start))
            try:
                with _quiet_experimental():
                    study.optimize(objective, n_trials=1, timeout=remaining, catch=(_SurplusTrial,))
            finally:
                if lock is not None:
                    lock.release()  # the objective released it, unless the trial failed before starting
            n_run += 1
    finally:
        if lock is not None:
            lock.close()
    return n_run


def _worker_main(spec: _WorkerSpec, conn) -> None:
    """Entry point of a worker process: run, then send ``("ok", n_run, cpu_seconds)`` or ``("error", exception)``."""
    try:
        if spec.n_threads:
            import torch

            torch.set_num_threads(spec.n_threads)
        message = ("ok", _run_worker(spec), time.process_time())
    except BaseException as err:  # every failure goes back to the parent
        message = ("error", err)
    try:
        conn.send(message)
    except Exception:  # an exception that does not pickle
        conn.send(("error", RuntimeError(f"{type(message[1]).__name__}: {message[1]}")))
    finally:
        conn.close()


#: Imported once by the fork server, not by every worker: this module (torch), what a process's first optimizer
#: imports (torch._dynamo) and what RDBStorage imports on first use (alembic, the ORM, the dialects): seconds each.
_PRELOAD = [__name__, "hapticlearn.models.torch", "torch._dynamo", "optuna", "optuna.storages._rdb.models",
            "sqlalchemy.orm", "sqlalchemy.dialects.sqlite", "sqlalchemy.dialects.postgresql.psycopg2", "psycopg2",
            "alembic.command", "alembic.config", "alembic.migration", "alembic.script", "alembic.runtime.environment"]


def _mp_context():
    """``forkserver`` (children forked from a clean server that imported torch once, never fork-after-use)
    where the platform has it, else ``spawn``."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return multiprocessing.get_context("spawn")


def _run_processes(spec: _WorkerSpec, seeds: list[int | None]) -> None:
    """Run one worker process per seed, wait for all, and raise the first worker error."""
    from dataclasses import replace

    ctx = _mp_context()
    n_threads = max(1, (os.cpu_count() or 1) // len(seeds))
    procs = []
    for k, seed in enumerate(seeds):
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_worker_main, args=(replace(spec, seed=seed, n_threads=n_threads), child),
                           name=f"hapticlearn-tune-{k}", daemon=False)
        proc.start()
        child.close()
        procs.append((k, proc, parent))
    errors, n_ok, died = [], 0, []
    for k, proc, conn in procs:
        message = None
        try:
            message = conn.recv()  # returns when the worker sends or its end closes (it died)
        except EOFError:
            pass
        proc.join()
        if message is None:
            code = proc.exitcode
            how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
            died.append(how)
            logger.warning("tune worker %d (pid %s) died (%s); a trial it was running is failed after the grace "
                           "period and retried", k, proc.pid, how)
        elif message[0] == "error":
            errors.append((k, message[1]))
        else:
            n_ok += 1
            logger.info("tune worker %d ran %d trial(s) in %.2f s of CPU", k, message[1], message[2])
    if not errors and not n_ok:
        raise RuntimeError(f"every tune worker died ({', '.join(died)}); rerun to resume the study")
    if errors:
        k, err = errors[0]
        if isinstance(err, (ValueError, KeyboardInterrupt)):
            raise err
        raise RuntimeError(f"tune worker {k} failed: {type(err).__name__}: {err}") from err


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
    n_workers: int = 1,
    heartbeat_interval: int = 60,
    grace_period: int | None = None,
    max_retry: int | None = 3,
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
    n_trials : int
        Finished (complete or pruned) trials the study holds at the end, over all workers and runs; failed
        trials do not count (a dead worker's trial is retried).
    timeout : float, optional
        Seconds after which a worker starts no new trial.
    storage : str, path or None
        SQLite file or an Optuna RDB URL (``postgresql://user:pw@host:5432/db``) holding the study; ``None``
        keeps it in memory (one worker only).
    random_state : int or None
        Study seed: the sampler seed of the one worker, or the root of the workers' seeds
        (:func:`worker_seeds`).
    n_workers : int
        Worker processes started here, each joining the study; other machines may join it too.
    heartbeat_interval, grace_period, max_retry
        Heartbeat of running trials (seconds), the age after which a silent trial is failed (default twice
        the interval), and how often one trial is re-queued (see :func:`make_storage`).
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
    for name, value, low in (("n_trials", n_trials, 1), ("n_workers", n_workers, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    url = storage_url(storage)
    if url is None and n_workers > 1:
        raise ValueError("several workers need a shared storage (a SQLite file or a postgresql:// URL), not None")
    rdb = None if url is None else make_storage(url, heartbeat_interval=heartbeat_interval,
                                                grace_period=grace_period, max_retry=max_retry)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=study_name or f"{type(estimator).__name__}-search",
        storage=rdb,
        load_if_exists=True,
        direction="minimize",
        pruner=_pruner(),
    )
    seeds = worker_seeds(random_state, n_workers, n_existing=len(study.get_trials(deepcopy=False)))
    study.sampler = _sampler(seeds[0])
    done = _counts(study)[0]
    if done:
        logger.info("resuming study %s: %d trial(s) done, %d to go", study.study_name, done,
                    max(0, n_trials - done))
    spec = _WorkerSpec(estimator_class=type(estimator), estimator_params=estimator.get_params(deep=False),
                       X=X, y=y, groups=groups, space=space, n_trials=n_trials,
                       timeout=timeout, url=url, study_name=study.study_name, seed=seeds[0],
                       heartbeat_interval=heartbeat_interval, grace_period=grace_period, max_retry=max_retry)
    if done < n_trials:
        if n_workers == 1:
            _run_worker(spec, study=study, storage=rdb)
        else:
            _run_processes(spec, seeds)
    return optuna.load_study(study_name=study.study_name, storage=rdb) if rdb is not None else study

