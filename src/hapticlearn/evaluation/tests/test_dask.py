"""A real Dask cluster (two worker processes): feature extraction and evaluation equal the single-process run.

One ``distributed.LocalCluster`` for the module (starting one costs seconds); joblib reaches it through
``joblib.parallel_config(backend="dask")``, the route ``docs/scale-out.md`` documents for any cluster. About
12 s of wall time on a quiet 2-core machine (the cluster start and the workers' first import of hapticlearn).
"""

from __future__ import annotations

import warnings

import joblib
import numpy as np
import pandas as pd
import pytest
from sklearn.ensemble import RandomForestClassifier
from sklearn.pipeline import make_pipeline

from hapticlearn.evaluation import Evaluation
from hapticlearn.features import ChannelStatistics, PHACStaticFeatures
from hapticlearn.features import _phac_static as ps
from hapticlearn.sim import make_demo_trials

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # distributed's notes on ports and memory limits
        cluster = distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
        )
        client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_penn_features_on_the_cluster_equal_the_serial_run(client, monkeypatch):
    monkeypatch.setattr(ps, "TRIALS_PER_TASK", 1)  # a task per trial, so both workers get one
    trials = make_demo_trials(n_objects=2, n_trials=1, random_state=3)
    fx = PHACStaticFeatures(mode="penn", eps=["slide"], fingers=("biotac0",), gripper=None).fit(trials)
    serial = fx.transform(trials)
    with joblib.parallel_config(backend="dask"):
        on_cluster = fx.transform(trials)  # n_jobs=None: the backend's workers
    np.testing.assert_array_equal(on_cluster, serial)
    assert len(client.scheduler_info()["workers"]) == 2


def test_evaluation_on_the_cluster_equals_the_serial_run(client, tmp_path):
    def pipelines():
        return {"rf": make_pipeline(ChannelStatistics(), RandomForestClassifier(10, random_state=0))}

    serial = Evaluation("demo/material", out=tmp_path / "serial").run(pipelines())
    with joblib.parallel_config(backend="dask"):
        on_cluster = Evaluation("demo/material", out=tmp_path / "dask").run(pipelines())
    pd.testing.assert_frame_equal(on_cluster.frame, serial.frame)
    assert on_cluster.folds == serial.folds
    for path in sorted((tmp_path / "serial" / "folds").rglob("*.json")):
        twin = tmp_path / "dask" / path.relative_to(tmp_path / "serial")
        assert twin.read_text() == path.read_text()
