"""Kerzel et al. 2019 (paper 003): NICO haptic object classification with CNN, LSTM and MLP.

Task: which of 16 objects is squeezed, from the 8 x 52 NICO input (§III-B: seven channels and the force norm,
scaled to [-1, 1]); the class *is* the object (100 squeezes each). Protocol: the paper's 10-fold cross-validation
over squeezes, stratified by object (:class:`~hapticlearn.model_selection.WithinObjectKFold`), so every object
straddles train and test and the results say ``object_overlap``. Inside every training fold one ninth of the
squeezes stops the training early (the 80/10/10 split of §IV), stratified by object as well: a held-out object would
be a class never trained on. Pipelines: the three channel-group CNNs of §IV-A and the CNN / LSTM / MLP of §IV-B
with the hyperparameters of Figure 5, scored with the chance and majority baselines.
"""

from __future__ import annotations

from typing import Any

from ._registry import check_out_dir, register

#: §IV-A (channel groups) and §IV-B (architectures): 10-fold CV accuracy on the real NICO recordings
PUBLISHED = {
    "position": {"": 0.253},
    "current": {"": 0.525},
    "tactile": {"": 0.476},
    "cnn": {"": 0.666},
    "lstm": {"": 0.598},
    "mlp": {"": 0.534},
}
#: the standard deviations over the ten folds the paper gives beside them
PUBLISHED_STD = {"position": 0.022, "current": 0.038, "tactile": 0.022, "cnn": 0.029, "lstm": 0.058, "mlp": 0.021}
#: training settings of the full mode (the paper stops on validation accuracy with patience 50); fast: 2 epochs
TRAINING = {"max_epochs": 150, "patience": 20}


def make_task(size: str = "default", *, random_state: int = 0):
    """The task: object identity of the simulated NICO squeezes (``size`` ``"tiny"`` or ``"default"``)."""
    from ..evaluation import Task

    return Task(
        "kerzel2019/object",
        dataset="sim:nico",
        target="object_id",
        data="simulated",
        objects_held_out=False,
        loader=_load,
        load_options={"size": size, "random_state": random_state},
        description="which of 16 objects the NICO hand squeezes (8 x 52 input of paper 003); the class is the object",
    )


def _load(data_home=None, *, size: str, random_state: int):
    from ..evaluation import TaskData
    from ._neural_data import load_nico_arrays

    loaded = load_nico_arrays(size, random_state=random_state)
    y = loaded["y"]
    return TaskData(loaded["X"], y, sorted(set(y.tolist())), y, loaded["trial_ids"], source=loaded["source"])


def make_pipelines(*, fast: bool = False, seed: int = 0) -> dict[str, Any]:
    """The six models of §IV; their early stopping holds out squeezes of every object, not whole objects."""
    import sklearn

    from ..models.torch import NicoCNNClassifier, NicoLSTMClassifier, NicoMLPClassifier

    common = {**TRAINING, "max_epochs": 2 if fast else TRAINING["max_epochs"], "random_state": seed}
    models = {
        "position": NicoCNNClassifier(channels="position", **common),
        "current": NicoCNNClassifier(channels="current", **common),
        "tactile": NicoCNNClassifier(channels="tactile", **common),
        "cnn": NicoCNNClassifier(**common),
        "lstm": NicoLSTMClassifier(**common),
        "mlp": NicoMLPClassifier(**common),
    }
    with sklearn.config_context(enable_metadata_routing=True):
        for model in models.values():
            model.set_fit_request(groups=False)  # no object ids: the validation ninth is stratified by object
    return models


@register(
    "kerzel2019",
    paper="003 Kerzel et al. 2019, NICO haptic object classification",
    description="channel-group CNNs and CNN/LSTM/MLP, 10-fold within-object CV on the simulated NICO preset",
    default_data="simulated NICO preset",
)
def run(out_dir, *, data=None, fast: bool = False, seed: int = 0, models: tuple[str, ...] | None = None) -> dict:
    """Run into ``out_dir`` (``results.json``/``.csv``, ``folds.json``, ``published.json``).

    ``fast`` uses the tiny preset (8 squeezes per object), 2 folds and 2 epochs; ``models`` picks some of the six.
    """
    from ..evaluation import Evaluation
    from ..model_selection import WithinObjectKFold
    from ..utils import write_json
    from ._neural_data import compare_published

    if data is not None:
        raise ValueError("kerzel2019 runs on the simulated NICO preset; --data is not supported yet")
    pipelines = make_pipelines(fast=fast, seed=seed)
    chosen = list(pipelines) if models is None else list(dict.fromkeys(models))
    unknown = sorted(set(chosen) - set(pipelines))
    if unknown:
        raise ValueError(f"models: unknown model(s) {unknown}; choose from {list(pipelines)}")
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    task = make_task("tiny" if fast else "default", random_state=seed)
    protocol = WithinObjectKFold(2 if fast else 10, random_state=seed)
    results = Evaluation(task, protocol, out=out_dir, random_state=seed).run({n: pipelines[n] for n in chosen})
    comparison = compare_published(
        results,
        "accuracy",
        {n: PUBLISHED[n] for n in chosen},
        note="ours: simulated NICO squeezes; published: the real NICO recordings of paper 003 (not comparable)",
    )
    for name in chosen:
        comparison["pipelines"][name]["all"]["published_std"] = PUBLISHED_STD[name]
    comparison["options"] = {"fast": fast, "seed": seed, "models": chosen}
    write_json(out_dir / "published.json", comparison, overwrite=False)
    return {**results.to_json(), "published": comparison}
