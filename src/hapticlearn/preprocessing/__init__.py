"""Preprocessing transformers: tactile signals (baseline, normalisation, PCA, PAC, resampling,
haptic images) and images (resizing, augmentation, blotting)."""

__all__: list[str] = []

# -- tactile (issue 5) --
from ._tactile_augment import SubsampleAugmenter, subsample_augment
from ._tactile_channels import FingerConcatenation, ForceNorm
from ._tactile_images import HAPTIC_IMAGE_LAYOUTS, HapticImage
from ._tactile_pac import PACDownsampler, PACStableCrop, unroll_pac
from ._tactile_pca import ElectrodePCA
from ._tactile_resample import FixedLengthResampler, TrimCompress, resample_signal, subsample_to
from ._tactile_scaling import BaselineZeroing, SignalMinMaxScaler, SignalStandardScaler

__all__ += [
    "BaselineZeroing",
    "ElectrodePCA",
    "FingerConcatenation",
    "FixedLengthResampler",
    "ForceNorm",
    "HAPTIC_IMAGE_LAYOUTS",
    "HapticImage",
    "PACDownsampler",
    "PACStableCrop",
    "SignalMinMaxScaler",
    "SignalStandardScaler",
    "SubsampleAugmenter",
    "TrimCompress",
    "resample_signal",
    "subsample_augment",
    "subsample_to",
    "unroll_pac",
]

# -- images (issue 5) --
from ._image_input import collect_images, image_keys  # noqa: E402
from ._images import Blot, CentreCrop, Greyscale, ImageAugmentation, ImageResize, blot_mask  # noqa: E402

__all__ += ["Blot", "CentreCrop", "Greyscale", "ImageAugmentation", "ImageResize"]
__all__ += ["blot_mask", "collect_images", "image_keys"]
