"""``vt60-visuotactile``: Corradi's VT60, optical tactile images and photos of 60 objects."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from .._trial import Trial
from .._trialset import TrialSet
from ..utils import logger
from ._base import DatasetInfo, dataset_path, register_dataset
from ._images import LazyImage

__all__ = ["load_vt60", "load_vt60_baseline"]

NAME = "vt60-visuotactile"
# the regexes of the dataset's PROVENANCE, on paths relative to the dataset folder
TOUCH_RE = re.compile(
    r"^touch/(?P<cdir>(?P<cid>\d{2})_(?P<cname>[a-z]+))/(?P<inst>\d{2})/"
    r"touch_(?P<label>\d+)_img_(?P<touch>\d+)_name_(?P=cname)_(?P<obj>[a-z0-9]+)"
    r"_at_(?P<x>-?\d+)_(?P<y>-?\d+)_(?P<z>-?\d+)\.jpg$"
)
VISION_RE = re.compile(
    r"^vision/(?P<cdir>(?P<cid>\d{2})_(?P<cname>[a-z]+))/(?P<inst>\d{2})/"
    r"IMG_inst_(?P<inst2>\d+)_img_(?P<view>\d+)_validframeID_(?P<frame>\d+)\.jpg$"
)
BASELINE = "touch/baselineForCalibration.jpg"
_TOUCH_SHAPE = (480, 640)
_PHOTO_SHAPE = (300, 300, 3)

CITATION = (
    "T. Corradi, P. Hall, P. Iravani, 'Object recognition combining vision and touch', Robotics and "
    "Biomimetics 4:2, 2017, doi:10.1186/s40638-017-0058-2. Data: T. Corradi, GitHub "
    "Exhor/deep_visuotactile_classification, commit 3c403f5c (2017), code/data/vt60."
)
SOURCE = (
    "GitHub Exhor/deep_visuotactile_classification, commit 3c403f5c1d831b50df455c9a476f2741a00fa766: "
    "code/data/vt60/touch/ and code/data/vt60/vision/ (hapticlearn registers a balanced subset: 11 touches and "
    "10 photos per object, plus the calibration frame and index.csv)"
)
LICENCE = "none stated (no licence for the data; default copyright stays with the author: cite, do not redistribute)"
CAVEATS = (
    "Photos and touches were recorded in separate sessions: they pair only through the object, any pairing "
    "of one photo with one touch is arbitrary.",
    "bottleempty and bottlefull are the same six bottles; empty and full bottles look almost identical.",
    "Probe x/y/z are raw integers from the file names; units and frame are not documented.",
    "Touch strength varies: 74 of the 660 kept touches barely deform the dome (mostly staplers and bowls).",
    "The source reserves touch numbers that are multiples of 4 for a final test; kept touches 12, 56 and 100 "
    "fall in that set (metadata column reserved_by_source).",
)


def _check_instances(cid: int, label: int, inst: int, rel: str) -> None:
    if label // 100 + 1 != cid or label % 100 != inst:
        raise ValueError(f"{rel}: label {label} does not match class {cid} and instance {inst}")


def load_vt60(data_home: str | os.PathLike | None = None) -> TrialSet:
    """Load VT60: one trial per touch (optical tactile image), photos as object images.

    Trials have no signals; each has one lazily read image, ``"tactile"`` (480 x 640, uint8
    greyscale). Trial ids are ``"<class>_<instance>_touch<NNN>"``, object ids
    ``"<class>_<instance>"`` (``"stapler_01"``); the object table has ``category`` (the class
    name, the classification target), ``class_id``, ``instance`` and ``name`` (the instance's short
    name). Trial metadata has the touch number, the probe position ``probe_x``/``probe_y``/``probe_z``
    parsed from the file name and ``reserved_by_source`` (touch numbers the source kept for a final
    test). Photos are object images ``"view<VV>"`` (300 x 300 x 3, uint8), read lazily. Class,
    instance and probe position come from the file names; the calibration frame is
    :func:`load_vt60_baseline`.

    Parameters
    ----------
    data_home : str or path-like, optional
        Folder that contains ``vt60-visuotactile/`` (see :func:`get_data_home`).

    Returns
    -------
    TrialSet
    """
    folder = dataset_path(NAME, data_home=data_home)
    touches, photos = [], []
    for path in sorted((folder / "touch").glob("*/*/*.jpg")):
        rel = path.relative_to(folder).as_posix()
        m = TOUCH_RE.match(rel)
        if m is None:
            raise ValueError(f"{path}: touch file name does not follow touch_<L>_img_<I>_name_<class>_<obj>_at_X_Y_Z")
        cid, inst, label = int(m["cid"]), int(m["inst"]), int(m["label"])
        _check_instances(cid, label, inst, rel)
        touches.append((cid, inst, int(m["touch"]), m, path))
    for path in sorted((folder / "vision").glob("*/*/*.jpg")):
        rel = path.relative_to(folder).as_posix()
        m = VISION_RE.match(rel)
        if m is None:
            raise ValueError(f"{path}: photo file name does not follow IMG_inst_<i>_img_<V>_validframeID_<F>.jpg")
        if int(m["inst2"]) != int(m["inst"]):
            raise ValueError(f"{rel}: instance {m['inst2']} in the name differs from folder {m['inst']}")
        photos.append((int(m["cid"]), int(m["inst"]), int(m["view"]), m, path))
    touches.sort(key=lambda t: t[:3])  # numeric order: file numbers are not zero-padded
    photos.sort(key=lambda p: p[:3])

    trials, objects = [], {}
    for cid, inst, touch, m, path in touches:
        object_id = f"{m['cname']}_{inst:02d}"
        objects.setdefault(object_id, {"category": m["cname"], "class_id": cid, "instance": inst, "name": m["obj"]})
        trials.append(
            Trial(
                {},
                trial_id=f"{object_id}_touch{touch:03d}",
                object_id=object_id,
                images={"tactile": LazyImage(path, _TOUCH_SHAPE, np.uint8)},
                meta={
                    "touch": touch,
                    "probe_x": int(m["x"]),
                    "probe_y": int(m["y"]),
                    "probe_z": int(m["z"]),
                    "reserved_by_source": touch % 4 == 0,
                    "file": path.relative_to(folder).as_posix(),
                },
            )
        )
    object_images: dict[str, dict[str, LazyImage]] = {}
    skipped = set()
    for _cid, inst, view, m, path in photos:
        object_id = f"{m['cname']}_{inst:02d}"
        if object_id not in objects:  # vision-only instances of the full set (03_ball/07, 08, 07_mug/07)
            skipped.add(object_id)
            continue
        object_images.setdefault(object_id, {})[f"view{view:02d}"] = LazyImage(path, _PHOTO_SHAPE, np.uint8)
    if skipped:
        logger.info("vt60: skipped the photos of %d objects that have no touches: %s", len(skipped), sorted(skipped))
    table = pd.DataFrame.from_dict(objects, orient="index")
    table.index.name = "object_id"
    return TrialSet(
        trials,
        objects=table,
        object_images=object_images,
        provenance={"dataset": NAME, "source": SOURCE, "licence": LICENCE, "citation": CITATION},
    )


def load_vt60_baseline(data_home: str | os.PathLike | None = None) -> np.ndarray:
    """The sensor's calibration frame ``touch/baselineForCalibration.jpg`` (480 x 640, uint8)."""
    folder: Path = dataset_path(NAME, data_home=data_home)
    return LazyImage(folder / BASELINE).load()


register_dataset(
    DatasetInfo(
        name=NAME,
        title="VT60: optical tactile images and photos of 60 household objects (10 classes x 6 instances)",
        description=(
            "Tadeo Corradi's VT60 database, balanced subset: for each of 60 objects (10 classes x 6 instances), "
            "11 greyscale touch images from the BathTip optical tactile sensor (640x480) and 10 colour photos "
            "(300x300) of the object on a red board, plus the sensor's calibration frame. 660 touches and 600 "
            "photos. Class, instance, touch number and probe position are parsed from the file names."
        ),
        citation=CITATION,
        licence=LICENCE,
        source=SOURCE,
        kind="trialset",
        loader=load_vt60,
        caveats=CAVEATS,
    )
)
