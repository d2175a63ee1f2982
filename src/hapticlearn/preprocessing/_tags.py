"""Estimator tags shared by hapticlearn's transformers and estimators: what input they take.

scikit-learn's :class:`~sklearn.utils.InputTags` say which arrays an estimator accepts; hapticlearn adds
whether it takes a :class:`~hapticlearn.TrialSet`, needs several EPs or modalities per case (so only a
TrialSet will do), works on images, and takes ``groups`` (object ids) in ``fit``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from sklearn.utils import InputTags, Tags

__all__ = ["HapticInputTags", "INPUT_KINDS", "haptic_tags"]


@dataclass(slots=True)
class HapticInputTags(InputTags):
    """scikit-learn's input tags plus hapticlearn's.

    Parameters
    ----------
    trialset : bool, default=False
        A TrialSet is accepted.
    multimodal : bool, default=False
        A case needs several EPs or modalities, so only a TrialSet is accepted.
    images : bool, default=False
        Input is images: a list, an array ``(n_images, height, width[, 3])`` or a TrialSet's images.
    groups : bool, default=False
        ``fit`` takes ``groups`` (object ids) to keep objects whole in its inner cross-validation.
    requires_groups : bool, default=False
        ``fit`` refuses to run without ``groups``.
    """

    trialset: bool = False
    multimodal: bool = False
    images: bool = False
    groups: bool = False
    requires_groups: bool = False


#: Input kinds: the tag values each implies.
INPUT_KINDS: dict[str, dict[str, bool]] = {
    "table": {},  # 2-D feature tables (n_cases, n_features)
    "series": {"two_d_array": False, "three_d_array": True, "trialset": True},  # (n_cases, n_channels, n_timepoints)
    "series_array": {"two_d_array": False, "three_d_array": True},  # 3-D arrays only
    "trialset": {"two_d_array": False, "trialset": True, "multimodal": True},
    "images": {"two_d_array": False, "three_d_array": True, "trialset": True, "images": True},
}


def haptic_tags(tags: Tags, kind: str = "table", **flags) -> Tags:
    """``tags`` with :class:`HapticInputTags` for an input ``kind`` of :data:`INPUT_KINDS`, then ``flags``."""
    values = {f.name: getattr(tags.input_tags, f.name) for f in fields(tags.input_tags)}
    tags.input_tags = HapticInputTags(**{**values, **INPUT_KINDS[kind], **flags})
    return tags
