"""Preprocessing transformers.

Tactile signals (papers 000, 001, 003, 004): baseline zeroing, normalisation, electrode PCA, PAC
handling, resampling and trimming, sub-sampling augmentation, haptic images, NICO force norm.
Images (papers 000, 002): greyscale, resizing, centre crop, augmentation, blotting.
"""

from ._image_input import collect_images, image_keys
from ._images import Blot, CentreCrop, Greyscale, ImageAugmentation, ImageResize, blot_mask
from ._segment import ContactSegmenter, hysteresis_runs, label_runs
from ._tactile_augment import SubsampleAugmenter, subsample_augment
from ._tactile_channels import FingerConcatenation, ForceNorm
from ._tactile_images import HAPTIC_IMAGE_LAYOUTS, HapticImage, haptic_image_pipeline
from ._tactile_pac import PACDownsampler, PACStableCrop, unroll_pac
from ._tactile_pca import ElectrodePCA
from ._tactile_resample import FixedLengthResampler, TrimCompress, resample_signal, subsample_to
from ._tactile_scaling import BaselineZeroing, SignalMinMaxScaler, SignalStandardScaler
from ._touch_disc import TouchDisc

__all__ = [
    "BaselineZeroing",
    "Blot",
    "CentreCrop",
    "ContactSegmenter",
    "ElectrodePCA",
    "FingerConcatenation",
    "FixedLengthResampler",
    "ForceNorm",
    "Greyscale",
    "HAPTIC_IMAGE_LAYOUTS",
    "haptic_image_pipeline",
    "hysteresis_runs",
    "label_runs",
    "HapticImage",
    "ImageAugmentation",
    "ImageResize",
    "PACDownsampler",
    "PACStableCrop",
    "SignalMinMaxScaler",
    "SignalStandardScaler",
    "SubsampleAugmenter",
    "TouchDisc",
    "TrimCompress",
    "blot_mask",
    "collect_images",
    "image_keys",
    "resample_signal",
    "subsample_augment",
    "subsample_to",
    "unroll_pac",
]
