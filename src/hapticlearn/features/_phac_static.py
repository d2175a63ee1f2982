"""The PHAC-1 "static" features (Chu et al. 2013, paper 004): 47 numbers per EP, as a transformer."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ..preprocessing._tags import haptic_tags
from ..utils._logging import logger
from ..utils._parallel import run_batches
from . import _phac_math as pm

__all__ = ["PHACStaticFeatures", "PENN_STATIC_NAMES", "penn_static_features", "TRIALS_PER_TASK"]

#: Trials per parallel task: fixed, so the batches (and the vectorised TDC fits) are the same for any n_jobs.
TRIALS_PER_TASK = 8


#: The 47 stored Penn column names, in stored order (``phac2-penn-bolt-features/_derived/feature_columns.csv``).
PENN_STATIC_NAMES: tuple[str, ...] = (
    *(f"{f}_f{k}" for f in ("pdc_rise_count", "pdc_area", "pdc_max") for k in (0, 1)),
    *(f"{f}_f{k}" for f in ("pac_energy", "pac_sc", "pac_sv", "pac_ss", "pac_sk") for k in (0, 1)),
    "tac_area_f0",
    "tac_area_f1",
    "tdc_exp_fit_f0",
    "tdc_exp_fit_f1",
    "gripper_min",
    "gripper_mean",
    "transform_distance",
    # interleaved halves [PC1, PC2] and [PC3, PC4] (spec §4.7)
    *(f"elec_pc{pc + (2 if half else 0)}_c{j}" for pc in (1, 2) for j in range(6) for half in (0, 1)),
)

_APERTURE = ("aperture", "JPos", "joint_position", "position", "pos")
_HEIGHT = ("z", "height", "tool_z")
_PAC_STATS = ("energy", "centroid", "variance", "skewness", "kurtosis")


def _unrolled_pac(sig: Signal, n_frames: int) -> tuple[np.ndarray, int]:
    """PAC as one chronological series and the number of sub-samples per frame."""
    data = sig.data
    if data.shape[0] == 1:
        x = data[0]
        if x.size % n_frames:
            raise ValueError(f"{x.size} PAC samples are not a whole number of sub-samples per {n_frames} frames")
        return x, x.size // n_frames
    if data.shape[1] != n_frames:
        raise ValueError(f"packed PAC has {data.shape[1]} frames, the DC signal {n_frames}")
    return data.T.reshape(-1), data.shape[0]  # (slots, frames): frame by frame, slots in acquisition order


def _tdc_baseline(base: dict | None) -> float:
    """What the TDC fit subtracts: the baseline EP's mean, or nothing (blind mode fits raw TDC)."""
    return base["tdc"] if base else 0.0


def penn_static_features(
    fingers: Sequence[dict[str, np.ndarray]],
    *,
    sfreq: float = 100.0,
    aperture: np.ndarray | None = None,
    height: np.ndarray | None = None,
    baselines: Sequence[dict[str, np.ndarray] | None] | None = None,
    mode: str = "penn",
    blind_baseline: str = "ep_mean",
    tdc_time_constants: Sequence[float] | None = None,
) -> np.ndarray:
    """The static feature vector of one EP from plain arrays, in the stored Penn order.

    Parameters
    ----------
    fingers : sequence of dict
        One dict per finger with ``pdc``, ``tac``, ``tdc`` (n,), ``electrodes`` (n, 19) and ``pac``
        (n, slots): 100 Hz frames, PAC as the sub-samples of each frame.
    sfreq : float
        Frame rate (``modern`` mode reports per-second rates and second-based areas).
    aperture, height : array (n,), optional
        Gripper aperture (m) and tool-frame height (m); missing values give NaN columns.
    baselines : sequence of dict or None, optional
        Per finger, the baseline means: ``pdc``, ``tac``, ``tdc`` (scalars), ``electrodes`` (19,),
        ``pac`` (slots,). ``None`` = *blind* mode: the EP's own means (PDC, TAC, PAC) and raw values
        for TDC (spec §5.1).
    mode : {"penn", "modern"}
    blind_baseline : {"ep_mean", "zero"}
        Without ``baselines``: subtract the EP's own means from PDC and TAC (the spec's blind mode) or
        nothing (``"zero"``: absolute levels, which keep the trial-to-trial ordering of PDC max/area
        and TAC area). PAC always uses the EP's per-slot means, TDC its raw values.
    tdc_time_constants : sequence of float, optional
        The TDC time constant of each finger, already fitted (:meth:`PHACStaticFeatures.transform`
        fits them for many trials at once, :func:`_phac_math.modern_tdc_time_constants`); default:
        fitted here.

    Returns
    -------
    ndarray of shape (10 * n_fingers + 3 + 24,)
        Per finger blocks as in :data:`PENN_STATIC_NAMES` (fingers interleaved, f0 then f1).
    """
    if mode not in ("penn", "modern"):
        raise ValueError(f"mode must be 'penn' or 'modern', got {mode!r}")
    if blind_baseline not in ("ep_mean", "zero"):
        raise ValueError(f"blind_baseline must be 'ep_mean' or 'zero', got {blind_baseline!r}")
    n_f = len(fingers)
    if not n_f:
        raise ValueError("fingers must hold at least one finger's arrays")
    baselines = list(baselines) if baselines is not None else [None] * n_f
    if len(baselines) != n_f:
        raise ValueError(f"baselines has {len(baselines)} entries for {n_f} fingers")
    if tdc_time_constants is not None and len(tdc_time_constants) != n_f:
        raise ValueError(f"tdc_time_constants has {len(tdc_time_constants)} entries for {n_f} fingers")
    per = {k: [] for k in ("rise", "area", "max", "pac", "tac", "tdc")}
    for i_f, (finger, base) in enumerate(zip(fingers, baselines)):
        pdc, tac, tdc = (np.asarray(finger[c], dtype=float) for c in ("pdc", "tac", "tdc"))
        pac = np.asarray(finger["pac"], dtype=float)
        zero = blind_baseline == "zero"
        b_pdc = base["pdc"] if base else (0.0 if zero else pdc.mean())
        b_tac = base["tac"] if base else (0.0 if zero else tac.mean())
        b_tdc = _tdc_baseline(base)
        b_pac = np.asarray(base["pac"]) if base else pac.mean(axis=0)
        y_pdc, y_tac, y_tdc = pdc - b_pdc, tac - b_tac, tdc - b_tdc
        pac_series = (pac - b_pac).reshape(-1)
        dx = 1.0 if mode == "penn" else 1.0 / sfreq
        per["rise"].append(pm.penn_rise(y_pdc) if mode == "penn" else pm.modern_rise(y_pdc, sfreq))
        per["area"].append(pm.trapezoid_area(y_pdc, dx))
        per["max"].append(float(np.max(y_pdc)))
        per["pac"].append(pm.pac_spectrum_features(pac_series, sfreq=sfreq * pac.shape[1], mode=mode))
        per["tac"].append(pm.trapezoid_area(y_tac, dx))
        if tdc_time_constants is not None:
            per["tdc"].append(float(tdc_time_constants[i_f]))
        else:
            per["tdc"].append(
                pm.penn_tdc_time_constant(y_tdc) if mode == "penn" else pm.modern_tdc_time_constant(y_tdc, sfreq)
            )
    electrodes = np.hstack([np.asarray(f["electrodes"], dtype=float) for f in fingers])
    if baselines[0] is not None:
        electrodes = electrodes - np.concatenate([np.asarray(b["electrodes"], dtype=float) for b in baselines])
    if mode == "penn":
        coef = pm.penn_electrode_polyfit(electrodes)
    else:
        coef = pm.modern_electrode_polyfit(electrodes)
    half1, half2 = coef[:2].ravel(), coef[2:].ravel()
    electrode_cols = np.column_stack([half1, half2]).ravel()
    if aperture is not None and np.size(aperture):
        grip = [float(np.min(aperture)), float(np.mean(aperture))]
    else:
        grip = [np.nan, np.nan]
    travel = float(height[0] - np.min(height)) if height is not None and np.size(height) else np.nan
    pac_cols = [per["pac"][k][s] for s in range(5) for k in range(n_f)]
    return np.array(
        [*per["rise"], *per["area"], *per["max"], *pac_cols, *per["tac"], *per["tdc"], *grip, travel, *electrode_cols]
    )


class PHACStaticFeatures(TransformerMixin, BaseEstimator):
    """The 47 PHAC "static" features per EP (PDC, PAC spectrum, TAC, TDC, gripper, electrodes).

    Follows Chu et al. 2013 (PHAC-1, paper 004); every column is defined in ``docs/features-penn.md``.
    Features are computed per trial (the electrode PCA is fitted on each trial's own frames, as in the
    paper); ``fit`` only records the layout, so nothing can leak between trials.

    With the defaults, ``fit`` finds the BioTac fingers and the gripper a TrialSet has and says what it
    used (``fingers_``, ``gripper_``; logged at INFO). Columns per EP: 10 per finger, 3 for the
    gripper, 24 for the electrodes: 34 (one finger), 37 (one finger + gripper), 44 (two fingers),
    47 (two fingers + gripper, the stored Penn layout).

    Parameters
    ----------
    mode : {"modern", "penn"}, default="modern"
        ``"penn"`` reproduces the Penn-computed stored features: causal FIR with its transient,
        filtfilt-smoothed two-sided spectrum, Penn's asymmetric edge padding, budget-limited
        Nelder–Mead fits on raw frame indices, no PCA sign convention, frame-based units.
        ``"modern"`` uses zero-phase filtering, least-squares fits (variable projection for the
        exponential, linear least squares on normalised time for the quintic), a fixed PCA sign
        (largest loading positive) and units of seconds.
    eps : list of str, optional
        EPs to describe (default: every EP all trials share, except ``baseline_ep``).
    fingers : tuple of str or "auto", default="auto"
        BioTac modalities (channels ``PDC``, ``TDC``, ``TAC``, ``E1``–``E19``); PAC is read from
        ``<finger>_pac`` (one channel at 22 × the frame rate, or 22 packed channels). ``"auto"``:
        every modality of the first trial's EPs that has those channels and a ``<finger>_pac``, in
        name order.
    gripper : str, None or "auto", default="auto"
        Modality with the aperture channel (``aperture``/``JPos``…) and optionally the height ``z``.
        ``None`` drops the three gripper columns; ``"auto"`` uses ``"gripper"`` where every trial has
        it in every EP used, and drops the columns otherwise.
    baseline_ep : str or None, default=None
        EP whose per-channel means are the baseline (Penn: ``MOVE_ARM_START_POSITION``). ``None`` is
        the *blind* mode of the spec (§5.1): each EP's own means for PDC, TAC and PAC, raw TDC.
    blind_baseline : {"ep_mean", "zero"}, default="ep_mean"
        What blind mode subtracts from PDC and TAC: the EP's own mean (the spec's blind mode; PDC max
        and the areas then describe the variation within the EP) or nothing (absolute levels, which
        correlate with the Penn values across trials). PAC always uses the EP's per-slot means.
    n_jobs : int or None, default=None
        Parallel workers (joblib) over batches of trials: ``None`` is 1 unless inside a
        ``joblib.parallel_config`` (e.g. a Dask cluster, ``docs/scale-out.md``), ``-1`` all cores.
        Worth it in ``penn`` mode (about 0.2 s of Nelder–Mead per trial); the batches do not depend on
        ``n_jobs``, so the features are bitwise the same for any number of workers.

    Attributes
    ----------
    eps_ : list of str
    fingers_ : tuple of str
        The BioTac modalities used.
    gripper_ : str or None
        The gripper modality used (``None``: no gripper columns).
    feature_names_out_ : ndarray of str
        ``ep__modality__channel__stat`` names; :data:`PENN_STATIC_NAMES` gives the stored names.
    penn_names_ : ndarray of str
        The stored Penn name of every output column (``hold__pdc_rise_count_f0``…).
    n_features_in_ : int
        Input channels read from a trial (fingers, their PAC and the gripper, over the EPs used).

    Examples
    --------
    >>> from hapticlearn.sim import make_demo_trials
    >>> trials = make_demo_trials(n_objects=2, n_trials=1)
    >>> fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None)
    >>> fx.fit_transform(trials).shape
    (2, 34)
    >>> PHACStaticFeatures(eps=["slide"]).fit(trials).fingers_  # what "auto" found
    ('biotac0',)
    """

    _parameter_constraints: dict = {
        "mode": [StrOptions({"modern", "penn"})],
        "eps": [list, tuple, None],
        "fingers": [list, tuple, StrOptions({"auto"})],
        "gripper": [str, None],
        "baseline_ep": [str, None],
        "blind_baseline": [StrOptions({"ep_mean", "zero"})],
        "n_jobs": [Integral, None],
    }

    def __init__(
        self,
        *,
        mode="modern",
        eps=None,
        fingers="auto",
        gripper="auto",
        baseline_ep=None,
        blind_baseline="ep_mean",
        n_jobs=None,
    ):
        self.mode = mode
        self.eps = eps
        self.fingers = fingers
        self.gripper = gripper
        self.baseline_ep = baseline_ep
        self.blind_baseline = blind_baseline
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "trialset")

    def _column_layout(self) -> tuple[list[str], list[str]]:
        fingers = list(self.fingers_)
        n_f = len(fingers)
        names: list[str] = []
        penn: list[str] = []
        for stat, channel in (("rise", "PDC"), ("area", "PDC"), ("max", "PDC")):
            names += [f"{f}__{channel}__{stat}" for f in fingers]
            penn += [f"pdc_{'rise_count' if stat == 'rise' else stat}_f{k}" for k in range(n_f)]
        for stat, short in zip(_PAC_STATS, ("energy", "sc", "sv", "ss", "sk")):
            names += [f"{f}_pac__PAC__{stat}" for f in fingers]
            penn += [f"pac_{short}_f{k}" for k in range(n_f)]
        names += [f"{f}__TAC__area" for f in fingers] + [f"{f}__TDC__time_constant" for f in fingers]
        penn += [f"tac_area_f{k}" for k in range(n_f)] + [f"tdc_exp_fit_f{k}" for k in range(n_f)]
        if self.gripper_ is not None:
            g = self.gripper_
            names += [f"{g}__aperture__min", f"{g}__aperture__mean", f"{g}__z__travel"]
            penn += ["gripper_min", "gripper_mean", "transform_distance"]
        elec = "biotac" if n_f > 1 else fingers[0]
        for pc in (1, 2):
            for j in range(6):
                for half in (0, 1):
                    names.append(f"{elec}__electrodes_pc{pc + 2 * half}__c{j}")
                    penn.append(f"elec_pc{pc + 2 * half}_c{j}")
        return names, penn

    def fit(self, X, y=None):
        """Record the EPs and column layout (no statistics are learned)."""
        self._validate_params()
        if not isinstance(X, TrialSet):
            raise TypeError(f"PHACStaticFeatures needs a TrialSet (several modalities per EP), got {type(X).__name__}")
        if not len(X):
            raise ValueError("cannot fit on an empty TrialSet")
        eps = list(self.eps) if self.eps is not None else [e for e in X._common([t.eps for t in X], "EP")]
        self.eps_ = [e for e in eps if e != self.baseline_ep]
        if not self.eps_:
            raise ValueError("no EP to describe")
        self.fingers_ = self._find_fingers(X[0]) if self.fingers == "auto" else tuple(self.fingers)
        if not self.fingers_:
            raise ValueError("fingers must name at least one BioTac modality")
        self.gripper_ = self._find_gripper(X)
        self._check_modalities(X)
        names, penn = self._column_layout()
        self.feature_names_out_ = np.asarray([f"{ep}__{n}" for ep in self.eps_ for n in names], dtype=object)
        self.penn_names_ = np.asarray([f"{ep}__{n}" for ep in self.eps_ for n in penn], dtype=object)
        self.n_features_in_ = self._n_channels(X[0])
        logger.info(
            "PHACStaticFeatures: EPs %s, fingers %s, gripper %s: %d columns per EP",
            ", ".join(self.eps_), ", ".join(self.fingers_), self.gripper_ or "none (no gripper columns)",
            len(names),
        )
        return self

    def _find_fingers(self, trial: Trial) -> tuple[str, ...]:
        """BioTac-like modalities of ``trial``: PDC, TAC, TDC, E1–E19 and a ``<name>_pac`` beside them."""
        needed = {"PDC", "TAC", "TDC", *(f"E{i}" for i in range(1, 20))}
        signals = trial.signals[self.eps_[0]]
        found = tuple(sorted(m for m, sig in signals.items() if needed <= set(sig.ch_names) and f"{m}_pac" in signals))
        if not found:
            raise ValueError(
                f"trial {trial.trial_id!r}, EP {self.eps_[0]!r}: no BioTac modality found (channels PDC, TAC, TDC, "
                f"E1–E19 and a '<name>_pac' modality); modalities present: {sorted(signals)}"
            )
        return found

    def _find_gripper(self, X: TrialSet) -> str | None:
        if self.gripper != "auto":
            return self.gripper
        has = all("gripper" in t.signals.get(ep, {}) for t in X for ep in self.eps_)
        return "gripper" if has else None

    def _check_modalities(self, X: TrialSet) -> None:
        """Every trial has every modality used, in every EP used (one clear error, not a KeyError later)."""
        mods = [m for f in self.fingers_ for m in (f, f"{f}_pac")] + ([self.gripper_] if self.gripper_ else [])
        eps = self.eps_ + ([self.baseline_ep] if self.baseline_ep else [])
        for trial in X:
            for ep in eps:
                if ep not in trial.signals:
                    raise ValueError(f"trial {trial.trial_id!r} has no EP {ep!r}; it has {list(trial.signals)}")
                missing = [m for m in mods if m not in trial.signals[ep]]
                if missing:
                    tactile_only = self.gripper_ in missing
                    hint = " (pass gripper=None or gripper='auto' for tactile-only data)" if tactile_only else ""
                    raise ValueError(
                        f"trial {trial.trial_id!r}, EP {ep!r} has no modality {missing[0]!r}{hint}; "
                        f"it has {sorted(trial.signals[ep])}"
                    )

    def _n_channels(self, trial: Trial) -> int:
        """Input channels read from a trial: every finger, its PAC and the gripper, in every EP used."""
        mods = [m for f in self.fingers_ for m in (f, f"{f}_pac")] + ([self.gripper_] if self.gripper_ else [])
        eps = self.eps_ + ([self.baseline_ep] if self.baseline_ep else [])
        return sum(trial.signals[ep][m].n_channels for ep in eps for m in mods if m in trial.signals.get(ep, {}))

    def _finger_arrays(self, trial: Trial, ep: str, finger: str) -> tuple[dict, int]:
        sig = trial.signal(ep, finger)
        data = sig.data
        try:
            idx = {c: sig.ch_names.index(c) for c in ("PDC", "TAC", "TDC")}
            elec = [sig.ch_names.index(f"E{i}") for i in range(1, 20)]
        except ValueError:
            raise ValueError(
                f"trial {trial.trial_id!r}, EP {ep!r}, modality {finger!r}: need channels PDC, TAC, TDC, E1–E19, "
                f"got {list(sig.ch_names)}"
            ) from None
        n = data.shape[1]
        try:
            pac, slots = _unrolled_pac(trial.signal(ep, f"{finger}_pac"), n)
        except ValueError as err:
            raise ValueError(f"trial {trial.trial_id!r}, EP {ep!r}, modality {finger + '_pac'!r}: {err}") from None
        return {
            "pdc": data[idx["PDC"]],
            "tac": data[idx["TAC"]],
            "tdc": data[idx["TDC"]],
            "electrodes": data[elec].T,
            "pac": pac.reshape(n, slots),
        }, n

    def _baseline(self, trial: Trial, finger: str) -> dict:
        arrays, _ = self._finger_arrays(trial, self.baseline_ep, finger)
        return {
            "pdc": arrays["pdc"].mean(),
            "tac": arrays["tac"].mean(),
            "tdc": arrays["tdc"].mean(),
            "electrodes": arrays["electrodes"].mean(axis=0),
            "pac": arrays["pac"].mean(axis=0),
        }

    def _gripper_arrays(self, trial: Trial, ep: str) -> tuple[np.ndarray, np.ndarray | None]:
        sig = trial.signal(ep, self.gripper_)
        ap = next((c for c in _APERTURE if c in sig.ch_names), None)
        if ap is None:
            raise ValueError(
                f"trial {trial.trial_id!r}, EP {ep!r}: no aperture channel ({'/'.join(_APERTURE)}) in "
                f"{self.gripper_!r}, which has {list(sig.ch_names)}"
            )
        height = None
        for mod in (self.gripper_, "kinematics"):
            if mod in trial.signals[ep]:
                s = trial.signals[ep][mod]
                hc = next((c for c in _HEIGHT if c in s.ch_names), None)
                if hc is not None:
                    height = s.data[s.ch_names.index(hc)]
                    break
        return sig.data[sig.ch_names.index(ap)], height

    def transform(self, X) -> np.ndarray:
        """Features of every trial, ``(n_trials, n_eps * n_columns)``.

        Trials go in fixed batches of :data:`TRIALS_PER_TASK` (to ``n_jobs`` workers when several).
        """
        check_is_fitted(self, "feature_names_out_")
        if not isinstance(X, TrialSet):
            raise TypeError(f"PHACStaticFeatures needs a TrialSet, got {type(X).__name__}")
        self._check_modalities(X)
        batches = [range(i, min(i + TRIALS_PER_TASK, len(X))) for i in range(0, len(X), TRIALS_PER_TASK)]
        parts = run_batches(
            PHACStaticFeatures._rows, [(self, [X[i] for i in batch]) for batch in batches], n_jobs=self.n_jobs,
            desc="PHAC static features",
        )
        out = np.concatenate([rows for rows, _ in parts]) if parts else np.empty((0, self.feature_names_out_.size))
        no_height = [ep for ep in self.eps_ if any(ep in eps for _, eps in parts)]
        if no_height:
            warnings.warn(
                f"no tool-frame height (z) in EP {no_height[0]!r}: the travel column is NaN", RuntimeWarning,
                stacklevel=2,
            )
        self._warn_unidentified_time_constants(out)
        return out

    def _ep_inputs(self, trial: Trial, ep: str) -> dict:
        """Keyword arguments of :func:`penn_static_features` for one EP of one trial."""
        fingers, sfreq = [], None
        for f in self.fingers_:
            arrays, _ = self._finger_arrays(trial, ep, f)
            fingers.append(arrays)
            sfreq = trial.signal(ep, f).sfreq
        baselines = [self._baseline(trial, f) for f in self.fingers_] if self.baseline_ep else None
        aperture = height = None
        if self.gripper_ is not None:
            aperture, height = self._gripper_arrays(trial, ep)
        return dict(fingers=fingers, sfreq=sfreq, aperture=aperture, height=height, baselines=baselines)

    def _rows(self, trials: Sequence[Trial]) -> tuple[np.ndarray, list[str]]:
        """Feature rows of ``trials`` (in modern mode every TDC time constant of the batch fitted at once), and
        the EPs where a trial has no tool-frame height (warned once by ``transform``: a worker's warnings would
        be lost, and ``warnings.catch_warnings`` is not thread-safe)."""
        inputs = [[self._ep_inputs(trial, ep) for ep in self.eps_] for trial in trials]
        taus = None
        if self.mode == "modern":
            series, rates = [], []
            for per_trial in inputs:
                for kw in per_trial:
                    bases = kw["baselines"] or [None] * len(kw["fingers"])
                    for finger, base in zip(kw["fingers"], bases):
                        series.append(np.asarray(finger["tdc"], dtype=float) - _tdc_baseline(base))
                        rates.append(kw["sfreq"])
            taus = iter(pm.modern_tdc_time_constants(series, rates)) if series else None
        n_f = len(self.fingers_)
        out = np.empty((len(trials), self.feature_names_out_.size))
        for i, (trial, per_trial) in enumerate(zip(trials, inputs)):
            row = []
            for ep, kw in zip(self.eps_, per_trial):
                tdc = [next(taus) for _ in range(n_f)] if taus is not None else None
                try:
                    values = penn_static_features(
                        **kw, mode=self.mode, blind_baseline=self.blind_baseline, tdc_time_constants=tdc
                    )
                except ValueError as err:  # e.g. an EP too short for the rise window or the PAC spectrum
                    raise ValueError(f"trial {trial.trial_id!r}, EP {ep!r}: {err}") from None
                if self.gripper_ is None:
                    values = np.delete(values, np.arange(10 * n_f, 10 * n_f + 3))
                row.append(values)
            out[i] = np.concatenate(row)
        no_height = sorted({ep for per_trial in inputs for ep, kw in zip(self.eps_, per_trial)
                            if self.gripper_ is not None and kw["height"] is None})
        return out, no_height

    def _warn_unidentified_time_constants(self, out: np.ndarray) -> None:
        """Modern mode's TDC time constant is NaN where the fit ran onto a bound (a flat or linear TDC): say so."""
        if self.mode != "modern":
            return
        cols = np.flatnonzero(["__TDC__time_constant" in n for n in self.feature_names_out_])
        n_nan = int(np.isnan(out[:, cols]).sum())
        if n_nan:
            warnings.warn(
                f"the TDC time constant could not be identified for {n_nan} of {out.shape[0] * cols.size} "
                "finger-EPs (a flat or linear temperature: the exponential fit runs onto a bound); those "
                "values are NaN — impute them (e.g. SimpleImputer) or use a model that accepts NaN",
                RuntimeWarning,
                stacklevel=3,
            )

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        check_is_fitted(self, "feature_names_out_")
        return self.feature_names_out_.copy()
