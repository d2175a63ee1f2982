"""``simulate_corpus``: a simulated corpus written shard by shard, never held in memory whole.

The object catalogue and its labels (small tables) are drawn once for the whole corpus, exactly as
:func:`~hapticlearn.sim.simulate` draws them; the objects are then cut into ``n_shards`` contiguous,
disjoint groups and each group's trials and photos are generated (by :func:`simulate`'s own runners),
written and dropped before the next. Every trial and photo comes from the random stream keyed by
(seed, stream, *global* object position, trial), so the corpus holds exactly the trials of
``simulate(preset, n_objects=..., n_trials=..., random_state=...)`` whatever ``n_shards`` is, in
shard order (within a shard, in :func:`simulate`'s order).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .._trialset import TrialSet
from ._objects import DEFAULT_DIFFICULTY
from ._simulate import _RUNNERS, Catalogue, _object_photos, make_catalogue

__all__ = ["simulate_corpus", "iter_simulated_shards"]


def iter_simulated_shards(
    preset: str,
    n_shards: int,
    *,
    n_objects: int | None = None,
    n_trials: int | None = None,
    size: str = "default",
    difficulty: str | None = None,
    random_state: int | None = 0,
) -> Iterator[TrialSet]:
    """The shards of a simulated corpus, generated one at a time (arguments as :func:`simulate_corpus`).

    Arguments are checked now; each shard is generated when the iterator reaches it.
    """
    difficulty = DEFAULT_DIFFICULTY if difficulty is None else difficulty
    if isinstance(n_shards, bool) or not isinstance(n_shards, (int, np.integer)) or n_shards < 1:
        raise ValueError(f"n_shards must be an integer >= 1, got {n_shards!r}")
    catalogue = make_catalogue(preset, n_objects, n_trials, size, difficulty, random_state)
    if n_shards > len(catalogue.objects):
        raise ValueError(
            f"n_shards={n_shards} is more than n_objects={len(catalogue.objects)}; each shard holds whole objects"
        )
    return _generate(catalogue, int(n_shards))


def _generate(catalogue: Catalogue, n_shards: int) -> Iterator[TrialSet]:
    c = catalogue
    provenance = {**c.provenance, "n_shards": str(n_shards)}
    for positions in np.array_split(np.arange(len(c.objects)), n_shards):
        first = int(positions[0])
        part = c.objects.iloc[positions]
        trials = _RUNNERS[c.preset](part, c.n_trials, c.knobs, c.seed, False, first)
        photos = _object_photos(c.preset, part, c.seed, first) if c.preset != "nico" else {}
        ids = set(part.index)
        yield TrialSet(
            trials,
            objects=part,
            multilabels={k: v.loc[[o for o in v.index if o in ids]] for k, v in c.multilabels.items()},
            object_images=photos,
            provenance=provenance,
        )


def simulate_corpus(
    preset: str,
    folder: str | Path,
    n_shards: int,
    *,
    n_objects: int | None = None,
    n_trials: int | None = None,
    size: str = "default",
    difficulty: str | None = None,
    random_state: int | None = 0,
    overwrite: bool = False,
    compression: str | None = "default",
    verbose: bool | None = None,
) -> Path:
    """Simulate a corpus into ``folder``: ``n_shards`` HDF5 shards and ``corpus.json``, one shard in memory at a time.

    Parameters are those of :func:`~hapticlearn.sim.simulate` (``difficulty=None``: its default),
    plus ``folder``, ``n_shards`` (shards hold disjoint, contiguous groups of whole objects, at most
    ``n_objects`` shards), ``overwrite`` and ``compression`` (as :func:`~hapticlearn.io.write_corpus`).
    The corpus holds the same trials, labels and photos as ``simulate(...)`` with the same arguments,
    whatever ``n_shards``; only the trial order (shard by shard) and the provenance entry ``n_shards`` differ.

    Returns
    -------
    Path
        The manifest ``folder/corpus.json``; open the corpus with ``read_trialset(folder)``.

    Examples
    --------
    >>> import tempfile
    >>> from hapticlearn import read_trialset
    >>> folder = tempfile.mkdtemp() + "/corpus"
    >>> _ = simulate_corpus("nico", folder, 4, size="tiny", random_state=0)
    >>> corpus = read_trialset(folder)
    >>> len(corpus), corpus.n_shards
    (128, 4)
    """
    from ..io import write_corpus

    folder = Path(folder)
    shards = iter_simulated_shards(
        preset,
        n_shards,
        n_objects=n_objects,
        n_trials=n_trials,
        size=size,
        difficulty=difficulty,
        random_state=random_state,
    )
    return write_corpus(shards, folder, overwrite=overwrite, compression=compression, verbose=verbose)
