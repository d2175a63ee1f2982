"""Distributed search: worker processes sharing one Optuna study on a real PostgreSQL server (``postgres_db``,
see ``conftest.py``) or a SQLite file; exact trial counts, a killed worker's trial retried, resume, seeds, errors."""

from __future__ import annotations

import json
import os
import signal
import socket
import threading
import time

import numpy as np
import pytest

torch = pytest.importorskip("torch")
optuna = pytest.importorskip("optuna")

from hapticlearn.models.torch import NicoLSTMClassifier  # noqa: E402
from hapticlearn.models.torch._tune import (  # noqa: E402
    _claim,
    _ClaimLock,
    _SurplusTrial,
    make_storage,
    storage_url,
    tune,
    worker_seeds,
)

SPACE = {"batch_size": ("int", 4, 16), "n_units": ("int", 4, 12)}


def _data(n_objects=6, per_object=4, shape=(4, 10), seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat([f"obj{k}" for k in range(n_objects)], per_object)
    y = np.repeat(np.array(["soft", "hard"] * (n_objects // 2)), per_object)
    X = rng.normal(size=(len(y), *shape)).astype(np.float32)
    X[y == "hard", 0] += 2.0
    return X, y, groups


def _template(max_epochs=2):
    return NicoLSTMClassifier(max_epochs=max_epochs, patience=None, validation_fraction=0.34, random_state=0)


def _states(study) -> dict[str, int]:
    """Trials per state; the finished ones (complete or pruned) as "DONE"."""
    out: dict[str, int] = {}
    for t in study.trials:
        name = "DONE" if t.state.name in ("COMPLETE", "PRUNED") else t.state.name
        out[name] = out.get(name, 0) + 1
    return out


def _check_once(study, n_trials: int) -> None:
    """n_trials finished, each trial number once, nothing failed (the claim lock of PostgreSQL and SQLite
    leaves no surplus trial), nothing left running or waiting."""
    assert _states(study) == {"DONE": n_trials}, _states(study)
    assert sorted(t.number for t in study.trials) == list(range(n_trials))


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


# ----------------------------------------------------------------------------- no server, no processes
def test_worker_seeds_derive_from_the_study_seed():
    assert worker_seeds(7, 1) == [7]  # one worker: the study seed itself (same seed, same study as before)
    seeds = worker_seeds(7, 4)
    assert len(set(seeds)) == 4 and 7 not in seeds and seeds == worker_seeds(7, 4)
    assert seeds[:2] != worker_seeds(8, 2)
    assert worker_seeds(None, 3) == [None, None, None]
    assert worker_seeds(7, 1, n_existing=3) != [7]  # a resumed study does not replay its first draws


def test_surplus_trial_is_the_newest_fresh_running_one():
    study = optuna.create_study()
    first, second = study.ask(), study.ask()
    study.tell(first, 1.0)
    _claim(second, n_trials=2)  # 1 complete + itself: fits
    racer = study.ask()  # a third, created by a racing worker
    with pytest.raises(_SurplusTrial, match="trial 2 is one too many"):
        _claim(racer, n_trials=2)
    _claim(second, n_trials=2)  # the older one keeps its place
    assert racer.user_attrs["surplus"].startswith("not run")
    study.tell(racer, state=optuna.trial.TrialState.FAIL)
    study.enqueue_trial({"x": 1.0})  # a queued trial (a retry, an enqueued point) is never the surplus
    queued = study.ask()
    with pytest.raises(_SurplusTrial):  # ... so the fresh one gives way instead
        _claim(second, n_trials=2)
    _claim(queued, n_trials=2)


def test_bad_storage_urls_are_one_line_errors(tmp_path):
    port = _free_port()  # nothing listens there
    shown = rf"storage postgresql\S*://hl:\*\*\*@127.0.0.1:{port}/x: cannot connect"
    with pytest.raises(ValueError, match=shown) as err:
        make_storage(f"postgresql://hl:secret@127.0.0.1:{port}/x")
    assert "secret" not in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ValueError, match="not a valid database URL"):
        make_storage("nosuchengine://host/db")
    with pytest.raises(ValueError, match="does not exist"):
        make_storage(tmp_path / "missing" / "study.db")
    with pytest.raises(ValueError, match="heartbeat_interval"):
        make_storage(tmp_path / "s.db", heartbeat_interval=0)
    X, y, groups = _data()
    with pytest.raises(ValueError, match="shared storage"):
        tune(_template(), X, y, groups=groups, space=SPACE, n_trials=2, storage=None, n_workers=2)


def test_cli_reports_an_unreachable_server_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli._app import app

    X, y, groups = _data()
    np.savez(tmp_path / "arrays.npz", X=X, y=y, groups=groups)
    (tmp_path / "search.yaml").write_text(
        "estimator: NicoLSTMClassifier\nparams: {max_epochs: 1, validation_fraction: 0.34}\n"
        f"space: table1\ndata: {{file: {tmp_path / 'arrays.npz'}}}\nn_trials: 1\n"
    )
    url = f"postgresql://postgres@127.0.0.1:{_free_port()}/hl"
    result = CliRunner().invoke(app, ["tune", str(tmp_path / "search.yaml"), "--storage", url, "--n-workers", "2"])
    assert result.exit_code == 1, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "cannot connect" in lines[0] and url.split("://")[1] in lines[0], result.output
    assert not (tmp_path / "search.db").exists()


# ----------------------------------------------------------------------------- real PostgreSQL server
# Worker processes start from a fork server that imports torch once per session; the four studies below take
# about 27 s of wall time together on a quiet 2-core machine, and run in the default suite: CI exercises the
# real server, real worker processes and a real SIGKILL.
def test_two_workers_on_postgres_finish_each_trial_once(postgres_db):
    X, y, groups = _data()
    study = tune(_template(), X, y, groups=groups, space=SPACE, n_trials=6, storage=postgres_db,
                 study_name="two", n_workers=2, heartbeat_interval=1)
    _check_once(study, 6)
    done = study.trials
    assert all(4 <= t.params["n_units"] <= 12 for t in done)
    assert all(np.isfinite(t.value) for t in done if t.state.name == "COMPLETE")
    workers = {t.user_attrs["worker"] for t in done}
    assert 1 <= len(workers) <= 2 and all(w.split(":")[1] != str(os.getpid()) for w in workers)  # processes
    again = tune(_template(), X, y, groups=groups, space=SPACE, n_trials=6, storage=postgres_db,
                 study_name="two", n_workers=2, heartbeat_interval=1)
    assert len(again.trials) == 6  # rerun of a finished study: nothing more


def test_claim_lock_is_exclusive_on_postgres_and_sqlite(postgres_db, tmp_path):
    import fcntl

    storage = make_storage(postgres_db, heartbeat_interval=1)  # the session's real server
    first, second = _ClaimLock(storage, "s"), _ClaimLock(storage, "s")
    try_lock = first._sql[0].replace("pg_advisory_lock", "pg_try_advisory_lock")
    first.acquire()
    assert second._conn.exec_driver_sql(try_lock).scalar() is False  # another session must wait
    first.release()
    assert second._conn.exec_driver_sql(try_lock).scalar() is True
    second._conn.exec_driver_sql(second._sql[1])
    assert _ClaimLock(storage, "other")._sql != first._sql  # one lock per study
    first.close()
    second.close()

    lock = _ClaimLock(make_storage(tmp_path / "s.db", heartbeat_interval=1), "s")
    lock.acquire()
    with open(tmp_path / "s.db.lock") as other, pytest.raises(BlockingIOError):
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
    lock.close()
    with open(tmp_path / "s.db.lock") as other:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)  # free again


def test_resume_on_postgres_keeps_completed_trials(postgres_db):
    X, y, groups = _data()
    first = tune(_template(), X, y, groups=groups, space=SPACE, n_trials=2, storage=postgres_db, study_name="r",
                 random_state=3, heartbeat_interval=1)
    kept = [(t.number, t.params, t.value) for t in first.trials]
    resumed = tune(_template(), X, y, groups=groups, space=SPACE, n_trials=3, storage=postgres_db, study_name="r",
                   random_state=3, heartbeat_interval=1)
    _check_once(resumed, 3)
    assert [(t.number, t.params, t.value) for t in resumed.trials[:2]] == kept
    assert resumed.trials[2].params != kept[0][1]  # the resumed sampler is seeded anew, not replayed
    # one worker, same seed: the same study again, in a fresh database as in a fresh run
    memory = tune(_template(), X, y, groups=groups, space=SPACE, n_trials=2, storage=None, random_state=3)
    assert [t.params for t in memory.trials] == [p for _, p, _ in kept]


def test_killed_worker_trial_is_failed_and_retried(postgres_db):
    X, y, groups = _data(shape=(4, 40))
    template = _template(max_epochs=25)  # trials of a second or so: the kill lands inside one
    n_trials, killed = 4, {}
    result: dict = {}

    def run():
        result["study"] = tune(template, X, y, groups=groups, space=SPACE, n_trials=n_trials, storage=postgres_db,
                               study_name="kill", n_workers=2, heartbeat_interval=1, grace_period=2)

    thread = threading.Thread(target=run)
    thread.start()
    url = storage_url(postgres_db)  # the bare postgresql:// URL with the installed driver, as tune uses it
    watcher = optuna.load_study(study_name="kill", storage=url) if _wait_for_study(url) else None
    deadline = time.monotonic() + 120
    while watcher is not None and not killed and time.monotonic() < deadline:
        for t in watcher.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
            if "worker" in t.user_attrs and len(t.params) == len(SPACE):  # fitting: its parameters are drawn
                killed = {"number": t.number, "pid": int(t.user_attrs["worker"].split(":")[1])}
                os.kill(killed["pid"], signal.SIGKILL)
                break
        time.sleep(0.02)
    thread.join(timeout=180)
    assert killed and not thread.is_alive()
    study = result["study"]
    dead = study.trials[killed["number"]]
    assert dead.state.name == "FAIL"  # marked failed once its heartbeat was older than the grace period
    retries = [t for t in study.trials if t.system_attrs.get("failed_trial") == killed["number"]]
    assert len(retries) == 1 and retries[0].state.name in ("COMPLETE", "PRUNED") and retries[0].params == dead.params
    assert _states(study) == {"DONE": n_trials, "FAIL": 1}  # the killed trial, nothing else failed or left
    assert retries[0].user_attrs["worker"] != f"{socket.gethostname()}:{killed['pid']}"  # a live worker ran it


def _wait_for_study(url, timeout=120.0) -> bool:
    import sqlalchemy.exc

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if optuna.study.get_all_study_names(url):
                return True
        except sqlalchemy.exc.SQLAlchemyError:  # tables not created yet
            pass
        time.sleep(0.1)
    return False


# ----------------------------------------------------------------------------- SQLite, the default
def test_sqlite_default_with_two_workers_from_the_cli(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli._app import app

    X, y, groups = _data()
    np.savez(tmp_path / "arrays.npz", X=X, y=y, groups=groups)
    (tmp_path / "search.yaml").write_text(
        "estimator: NicoLSTMClassifier\nparams: {max_epochs: 2, patience: null, validation_fraction: 0.34}\n"
        f"space: {{n_units: [int, 4, 12]}}\ndata: {{file: {tmp_path / 'arrays.npz'}}}\nn_trials: 4\n"
        "heartbeat_interval: 1\n"
    )
    result = CliRunner().invoke(app, ["tune", str(tmp_path / "search.yaml"), "--n-workers", "2", "--json"])
    assert result.exit_code == 0, result.output
    record = json.loads(result.output[result.output.index("{"):])
    assert record["n_trials"] == 4 and record["n_failed"] == 0 and record["n_workers"] == 2
    study = optuna.load_study(study_name=record["study"], storage=f"sqlite:///{tmp_path / 'search.db'}")
    _check_once(study, 4)
