"""The object catalogue: physical parameters by material family, graded labels, colours, shapes, names.

Every object is drawn from one of eight material families (foam, plastic, paper, fabric, organic,
stone, glass, metal — the PHAC-2 classes of paper 001). A family fixes the *distribution* of the
physical parameters, so objects of one family resemble each other while overlapping with their
neighbours (a stiff foam and a soft fabric; a rough plastic and a smooth paper). The parameters are
the quantities the sensor models in :mod:`hapticlearn.sim` need:

========================  ==============================================================
column                    meaning (unit)
========================  ==============================================================
``stiffness``             Hertz-like contact stiffness ``k`` in ``F = k d^1.5`` (N/mm^1.5)
``thickness_mm``          thickness between the two flat sides the gripper closes on (mm)
``diameter_mm``           size across the hand for grasps (mm)
``effusivity``            thermal effusivity ``sqrt(k rho c)`` (W s^0.5 m^-2 K^-1)
``roughness_um``          surface roughness amplitude Ra (µm)
``texture_wavelength_mm`` dominant spatial wavelength of the texture (mm): long = coarse
``friction_static``       static friction coefficient against silicone skin
``friction_kinetic``      kinetic friction coefficient (≤ static)
``stickiness``            adhesion of skin to the surface (0–1)
``damping``               viscoelastic loss: share of force that relaxes under hold (0–1)
``porosity``              open-pore fraction (0–1)
``fibrousness``           pile / hair height relative to fabric (0–1)
``asymmetry``             0 for a sphere, 1 for a very irregular object
========================  ==============================================================

Graded labels follow paper 001 (hardness 6 classes, thermal conductivity 6, roughness 4, texture
3 from coarsest to finest): bins of the physical parameters with fixed edges. In the ``calibrated``
difficulty (the default) each object's grade is read with an object-specific offset (``grade_overlap``),
so grades overlap in their parameter as human-graded classes do; in ``easy``/``medium``/``hard`` a grade is
exactly the bin of one parameter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "FAMILIES",
    "COLOURS",
    "SHAPES",
    "DIFFICULTIES",
    "DEFAULT_DIFFICULTY",
    "make_objects",
    "grade_properties",
]

#: The material families, in PHAC-2 order; the number is the hundreds digit of an object code.
FAMILIES = ("foam", "plastic", "paper", "fabric", "organic", "stone", "glass", "metal")
_FAMILY_CODE = {f: i + 1 for i, f in enumerate(FAMILIES)}
#: Objects per family in PHAC-2's 60 (the proportions of a default corpus).
_PHAC2_COUNTS = {"foam": 16, "plastic": 12, "paper": 13, "fabric": 7, "organic": 5, "stone": 2, "glass": 2, "metal": 3}

#: The six shapes; ``asymmetry`` of each (sphere symmetric, irregular very asymmetric).
SHAPES = ("cuboid", "cylinder", "sphere", "flat", "bottle", "irregular")
_SHAPE_ASYMMETRY = {"sphere": 0.0, "cylinder": 0.35, "bottle": 0.5, "cuboid": 0.45, "flat": 0.6, "irregular": 1.0}

#: PHAC-2's 19 colour names (paper 000, Table 1) with an sRGB value; "multicolored" and "transparent"
#: are rendered specially by the camera model.
COLOURS = {
    "silver": (192, 192, 200),
    "light_blue": (140, 190, 230),
    "brown": (120, 80, 45),
    "white": (240, 240, 240),
    "black": (25, 25, 28),
    "yellow": (235, 210, 40),
    "dark_blue": (30, 45, 120),
    "multicolored": (180, 120, 90),
    "deep_red": (120, 20, 30),
    "pink": (240, 150, 190),
    "khaki": (190, 175, 120),
    "gray": (128, 128, 128),
    "off_white": (225, 220, 200),
    "dark_green": (30, 80, 40),
    "transparent": (210, 225, 230),
    "green": (60, 170, 70),
    "red": (215, 35, 35),
    "milky_white": (245, 245, 230),
    "orange": (240, 140, 30),
}


@dataclass(frozen=True)
class _Family:
    """Distribution of the physical parameters of one material family (log10 scales where noted)."""

    log_stiffness: tuple[float, float]  # mean, sd of log10 N/mm^1.5
    thickness: tuple[float, float]  # uniform range, mm
    log_effusivity: tuple[float, float]
    log_roughness: tuple[float, float]  # log10 µm
    log_wavelength: tuple[float, float]  # log10 mm
    friction: tuple[float, float]  # static mean, static-kinetic gap mean
    stickiness: float
    damping: float
    porosity: float
    fibrousness: float
    colours: tuple[str, ...]
    shapes: dict[str, float]
    nouns: tuple[str, ...]


_FAMILY_PARAMS = {
    "foam": _Family(
        (-1.2, 0.3),
        (20, 70),
        (1.6, 0.15),
        (1.5, 0.3),
        (0.0, 0.3),
        (0.9, 0.3),
        0.3,
        0.55,
        0.8,
        0.1,
        ("yellow", "gray", "black", "pink", "light_blue", "green", "white", "orange", "dark_blue"),
        {"cuboid": 0.5, "cylinder": 0.2, "flat": 0.2, "irregular": 0.05, "sphere": 0.05},
        (
            "soft_foam",
            "sponge",
            "foam_block",
            "pool_noodle",
            "foam_sample",
            "package_foam",
            "bumpy_foam",
            "car_sponge",
            "kitchen_sponge",
        ),
    ),
    "plastic": _Family(
        (1.0, 0.5),
        (15, 80),
        (2.7, 0.1),
        (0.0, 0.5),
        (-0.5, 0.4),
        (0.45, 0.1),
        0.15,
        0.15,
        0.02,
        0.0,
        ("black", "white", "transparent", "yellow", "red", "light_blue", "dark_blue", "gray", "milky_white"),
        {"cuboid": 0.4, "bottle": 0.3, "cylinder": 0.15, "flat": 0.1, "sphere": 0.05},
        (
            "plastic_box",
            "acrylic",
            "soap_dispenser",
            "cutting_board",
            "bubble_wrap",
            "plastic_container",
            "pen_case",
            "tarp",
        ),
    ),
    "paper": _Family(
        (0.5, 0.5),
        (15, 60),
        (2.45, 0.12),
        (0.6, 0.3),
        (-0.7, 0.3),
        (0.5, 0.1),
        0.05,
        0.3,
        0.3,
        0.2,
        ("white", "off_white", "brown", "multicolored", "khaki", "red", "dark_blue", "black"),
        {"cuboid": 0.7, "flat": 0.2, "cylinder": 0.1},
        (
            "cardboard_box",
            "notepad",
            "cover_book",
            "toilet_paper",
            "kleenex_package",
            "cushioned_envelope",
            "cookie_box",
            "index_card_case",
        ),
    ),
    "fabric": _Family(
        (-0.8, 0.35),
        (15, 50),
        (1.9, 0.15),
        (1.6, 0.3),
        (-0.3, 0.3),
        (0.7, 0.2),
        0.1,
        0.6,
        0.5,
        0.8,
        ("white", "off_white", "yellow", "khaki", "pink", "green", "dark_green", "gray", "brown"),
        {"flat": 0.5, "irregular": 0.3, "cuboid": 0.2},
        ("pillowcase", "felt", "placemat", "dish_cloth", "flour_sack", "shower_cloth", "microfiber_pad"),
    ),
    "organic": _Family(
        (0.3, 0.8),
        (15, 60),
        (2.3, 0.25),
        (1.8, 0.35),
        (0.2, 0.35),
        (0.6, 0.15),
        0.1,
        0.4,
        0.5,
        0.4,
        ("brown", "khaki", "off_white", "dark_green"),
        {"flat": 0.4, "irregular": 0.4, "cuboid": 0.2},
        ("cork_board", "coco_liner", "loofah", "wood_sample", "mdf_sample", "cork_layered"),
    ),
    "stone": _Family(
        (2.6, 0.2),
        (30, 80),
        (3.2, 0.08),
        (1.8, 0.3),
        (0.0, 0.3),
        (0.7, 0.1),
        0.0,
        0.05,
        0.3,
        0.0,
        ("gray", "deep_red", "brown", "khaki"),
        {"cuboid": 0.8, "irregular": 0.2},
        ("concrete", "brick", "slate_tile", "marble_block"),
    ),
    "glass": _Family(
        (2.8, 0.15),
        (40, 80),
        (3.15, 0.05),
        (-1.0, 0.3),
        (-1.0, 0.3),
        (0.4, 0.05),
        0.3,
        0.02,
        0.0,
        0.0,
        ("transparent", "green", "dark_green"),
        {"bottle": 0.7, "cylinder": 0.3},
        ("oil_bottle", "cologne_container", "glass_jar", "glass_vase"),
    ),
    "metal": _Family(
        (3.0, 0.15),
        (15, 60),
        (4.0, 0.15),
        (-0.5, 0.4),
        (-0.8, 0.3),
        (0.35, 0.1),
        0.05,
        0.02,
        0.0,
        0.0,
        ("silver", "gray"),
        {"cylinder": 0.5, "cuboid": 0.3, "bottle": 0.2},
        ("aluminum_bar", "steel_vase", "pinball_launcher", "tin_can", "steel_block"),
    ),
}

#: Difficulty presets. ``spread``: how far objects of one family spread (and so overlap); ``noise``: sensor
#: noise; ``placement``: where the object sits and where each fingertip touches it; ``raters``: the raters'
#: disagreement; ``drift``: sensor drift and session offsets. The nuisance knobs of issue 16 (1 or 0 in the
#: old presets, so ``easy``/``medium``/``hard`` generate what they always did): ``stiffness_jitter`` multiplies
#: the per-trial spread of the stiffness felt (× e^N(0, 0.05 · placement · it)); ``force_jitter`` the sd of the
#: per-trial log variation of the controller's force thresholds and of the PDC gain; ``heterogeneity``
#: multiplies how much a touched patch differs from the object's nominal roughness and grain, and adds that
#: per-trial thermal-contact variation (log10 sd 0.2 · (it − 1)); ``thermal_history``: sd (K) of the finger's
#: temperature left from earlier touches at the start of a trial; ``grade_overlap``: sd (log10 units) of the
#: object-specific offset between a graded property and the parameter it is binned from, so grades overlap.
#: ``calibrated`` (the default) is set from the calibration report against the real corpora
#: (``hapticlearn simulate --calibrate``, docs/simulation.md); it applies to PHAC-like corpora, the only ones
#: with real raw recordings to calibrate against (``vhac``, ``nico`` and ``vt`` use ``medium`` under it).
_OLD = {
    "stiffness_jitter": 1.0,
    "force_jitter": 0.0,
    "heterogeneity": 1.0,
    "thermal_history": 0.0,
    "grade_overlap": 0.0,
}
DIFFICULTIES = {
    "easy": {"spread": 0.6, "noise": 0.5, "placement": 0.5, "raters": 0.5, "drift": 0.5, **_OLD},
    "medium": {"spread": 1.0, "noise": 1.0, "placement": 1.0, "raters": 1.0, "drift": 1.0, **_OLD},
    "hard": {"spread": 1.5, "noise": 2.0, "placement": 1.7, "raters": 1.5, "drift": 2.0, **_OLD},
    "calibrated": {
        "spread": 1.0,
        "noise": 1.5,
        "placement": 1.5,
        "raters": 2.0,
        "drift": 2.0,
        "stiffness_jitter": 6.0,
        "force_jitter": 0.15,
        "heterogeneity": 2.0,
        "thermal_history": 1.0,
        "grade_overlap": 0.35,
    },
}
#: The difficulty :func:`~hapticlearn.sim.simulate` and :func:`make_objects` use by default.
DEFAULT_DIFFICULTY = "calibrated"

# Fixed bin edges of the graded properties (paper 001): a grade means the same in every corpus.
_HARDNESS_EDGES = (-1.0, -0.4, 0.3, 1.0, 2.0)  # log10 stiffness → 1 (softest) … 6 (hardest)
_THERMAL_EDGES = (1.75, 2.2, 2.55, 2.9, 3.5)  # log10 effusivity → 1 (lowest) … 6 (highest)
_ROUGHNESS_EDGES = (-0.3, 0.7, 1.5)  # log10 Ra → 1 (smoothest) … 4 (roughest)
_TEXTURE_EDGES = (-0.6, 0.0)  # log10 wavelength → 3 (finest) … 1 (coarsest)


def check_difficulty(difficulty: str) -> dict[str, float]:
    """The knob values of a difficulty preset; a clear error for an unknown name."""
    if difficulty not in DIFFICULTIES:
        raise ValueError(f"difficulty must be one of {sorted(DIFFICULTIES)}, got {difficulty!r}")
    return DIFFICULTIES[difficulty]


def family_counts(n_objects: int, families: tuple[str, ...] = FAMILIES) -> dict[str, int]:
    """Split ``n_objects`` over ``families`` in PHAC-2's proportions, at least one each when possible."""
    if n_objects < 1:
        raise ValueError(f"n_objects must be >= 1, got {n_objects}")
    weights = np.array([_PHAC2_COUNTS[f] for f in families], dtype=float)
    share = weights / weights.sum() * n_objects
    counts = np.floor(share).astype(int)
    order = np.argsort(-(share - counts), kind="stable")
    counts[order[: n_objects - counts.sum()]] += 1  # largest remainders
    if n_objects >= len(families):  # every family present: take from the largest
        for i in np.flatnonzero(counts == 0):
            counts[int(np.argmax(counts))] -= 1
            counts[i] = 1
    return {f: int(c) for f, c in zip(families, counts)}


def _grade(values: np.ndarray, edges: tuple[float, ...]) -> np.ndarray:
    return np.searchsorted(np.asarray(edges), values, side="right") + 1


def grade_properties(objects: pd.DataFrame, *, overlap: float = 0.0, random_state: int | None = 0) -> pd.DataFrame:
    """Graded labels of paper 001 from the physical columns: hardness, thermal_conductivity, roughness, texture.

    With ``overlap = 0`` a grade is a fixed bin of one parameter's log10. With ``overlap > 0`` each object's
    grade is the bin of that log10 plus an object-specific offset N(0, overlap) (how a grader, or a property the
    parameter does not capture, places the object), so neighbouring grades overlap in the parameter, as
    human-graded classes do. The offsets come from their own random stream (``random_state``).
    """
    if overlap < 0:
        raise ValueError(f"overlap must be >= 0, got {overlap}")
    columns = (
        ("hardness", "stiffness", _HARDNESS_EDGES),
        ("thermal_conductivity", "effusivity", _THERMAL_EDGES),
        ("roughness", "roughness_um", _ROUGHNESS_EDGES),
        ("texture", "texture_wavelength_mm", _TEXTURE_EDGES),
    )
    offsets = np.zeros((len(objects), len(columns)))
    if overlap > 0:
        seed = 0 if random_state is None else int(random_state)
        offsets = np.random.default_rng([seed, 103]).normal(0, overlap, offsets.shape)
    out = pd.DataFrame(index=objects.index)
    for j, (grade, column, edges) in enumerate(columns):
        out[grade] = _grade(np.log10(objects[column].to_numpy()) + offsets[:, j], edges)
    out["texture"] = len(_TEXTURE_EDGES) + 2 - out["texture"]
    return out.astype(np.int64)


def _draw_physics(family: str, rng: np.random.Generator, spread: float) -> dict[str, float]:
    fam = _FAMILY_PARAMS[family]
    log_k = rng.normal(fam.log_stiffness[0], fam.log_stiffness[1] * spread)
    mu_s = float(np.clip(rng.normal(fam.friction[0], 0.08 * spread), 0.15, 1.6))
    gap = float(np.clip(rng.normal(fam.friction[1], 0.05 * spread), 0.0, mu_s - 0.05))
    return {
        "stiffness": float(10**log_k),
        "thickness_mm": float(rng.uniform(*fam.thickness)),
        "effusivity": float(10 ** rng.normal(fam.log_effusivity[0], fam.log_effusivity[1] * spread)),
        "roughness_um": float(10 ** rng.normal(fam.log_roughness[0], fam.log_roughness[1] * spread)),
        "texture_wavelength_mm": float(10 ** rng.normal(fam.log_wavelength[0], fam.log_wavelength[1] * spread)),
        "friction_static": mu_s,
        "friction_kinetic": mu_s - gap,
        "stickiness": float(np.clip(rng.normal(fam.stickiness, 0.12 * spread), 0.0, 1.0)),
        "damping": float(np.clip(rng.normal(fam.damping, 0.1 * spread), 0.0, 0.95)),
        "porosity": float(np.clip(rng.normal(fam.porosity, 0.12 * spread), 0.0, 1.0)),
        "fibrousness": float(np.clip(rng.normal(fam.fibrousness, 0.12 * spread), 0.0, 1.0)),
    }


def _choice(rng: np.random.Generator, options: dict[str, float] | tuple[str, ...]) -> str:
    if isinstance(options, dict):
        names = list(options)
        p = np.array([options[n] for n in names], dtype=float)
        return names[int(rng.choice(len(names), p=p / p.sum()))]
    return options[int(rng.integers(len(options)))]


def _row(family: str, rng: np.random.Generator, spread: float) -> dict:
    fam = _FAMILY_PARAMS[family]
    row = {"category": family, "material": family}
    row.update(_draw_physics(family, rng, spread))
    row["colour"] = _choice(rng, fam.colours)
    row["shape"] = _choice(rng, fam.shapes)
    row["asymmetry"] = float(np.clip(_SHAPE_ASYMMETRY[row["shape"]] + rng.normal(0, 0.05), 0.0, 1.0))
    row["diameter_mm"] = float(row["thickness_mm"] * rng.uniform(1.0, 1.6))
    noun = _choice(rng, fam.nouns)
    row["name"] = f"{row['colour']}_{noun}"
    return row


def _finish(
    rows: list[dict], ids: list[str], rng: np.random.Generator, overlap: float = 0.0, seed: int = 0
) -> pd.DataFrame:
    table = pd.DataFrame(rows, index=pd.Index(ids, name="object_id"))
    rgb = np.array([COLOURS[c] for c in table["colour"]], dtype=float)
    rgb = np.clip(rgb + rng.normal(0, 8, rgb.shape), 0, 255).round().astype(np.int64)
    table["colour_r"], table["colour_g"], table["colour_b"] = rgb.T
    table = table.join(grade_properties(table, overlap=overlap, random_state=seed))
    first = [
        "name",
        "category",
        "material",
        "hardness",
        "thermal_conductivity",
        "roughness",
        "texture",
        "colour",
        "shape",
    ]
    return table[first + [c for c in table.columns if c not in first]]


# Catalogue templates of the other corpora: (name, family, shape, colour, diameter mm, log10 stiffness,
# asymmetry). NICO: the 16 objects of paper 003 (Fig. 3); VHAC: 11 kinds of grasped household
# objects, two instances each (22, as in paper 000); VT: VT60's 10 classes × 6 instances (paper 002).
_NICO_OBJECTS = (
    ("red_ball", "plastic", "sphere", "red", 65, -0.2, 0.0),
    ("red_dice", "foam", "cuboid", "red", 30, 0.3, 0.2),
    ("yellow_banana", "fabric", "irregular", "yellow", 35, -1.0, 0.9),
    ("blue_ball", "plastic", "sphere", "dark_blue", 85, 0.0, 0.0),
    ("red_banana", "plastic", "irregular", "red", 35, 1.5, 0.9),
    ("red_sponge", "foam", "cuboid", "red", 20, -1.3, 0.4),
    ("green_cucumber", "plastic", "cylinder", "green", 35, 1.2, 0.8),
    ("purple_grapes", "plastic", "irregular", "pink", 45, 0.8, 0.9),
    ("red_tomato", "plastic", "sphere", "red", 45, 0.3, 0.15),
    ("orange_carrot", "plastic", "irregular", "orange", 28, 1.3, 0.85),
    ("green_pepper", "foam", "irregular", "green", 50, -1.4, 0.5),
    ("purple_duck", "plastic", "irregular", "pink", 50, 0.2, 0.7),
    ("orange_fish", "plastic", "irregular", "orange", 30, 0.6, 0.8),
    ("yellow_dice", "foam", "cuboid", "yellow", 30, 0.8, 0.2),
    ("green_figure", "plastic", "irregular", "green", 30, 1.0, 0.9),
    ("black_hat", "fabric", "irregular", "black", 60, 0.4, 0.6),
)
_VHAC_KINDS = (
    ("cleaning_sponge", "foam", "flat", ("yellow", "green"), 15, -1.1, 0.6),
    ("paper_cup", "paper", "cylinder", ("white", "brown"), 70, 0.2, 0.35),
    ("plastic_bottle", "plastic", "bottle", ("transparent", "light_blue"), 60, 0.5, 0.5),
    ("tin_can", "metal", "cylinder", ("silver", "red"), 65, 2.8, 0.35),
    ("glass_jar", "glass", "cylinder", ("transparent", "green"), 70, 2.8, 0.35),
    ("plush_toy", "fabric", "irregular", ("pink", "brown"), 60, -1.0, 1.0),
    ("tennis_ball", "fabric", "sphere", ("yellow", "green"), 65, 0.3, 0.0),
    ("cardboard_box", "paper", "cuboid", ("brown", "white"), 60, 0.6, 0.45),
    ("rubber_duck", "plastic", "irregular", ("yellow", "orange"), 55, 0.0, 0.8),
    ("wooden_block", "organic", "cuboid", ("brown", "khaki"), 40, 2.2, 0.45),
    ("foam_ball", "foam", "sphere", ("orange", "light_blue"), 60, -1.3, 0.0),
)
_VT60 = {
    "stapler": (
        "metal",
        "cuboid",
        1.6,
        ("greyred", "smallblack", "nicedayblack", "blackandgrey", "plainblackbigbase", "red"),
    ),
    "bottleempty": (
        "plastic",
        "bottle",
        0.0,
        ("buxton", "volvic", "gingerale", "coopsummerfruits", "ribena", "smallbuxton"),
    ),
    "ball": (
        "plastic",
        "sphere",
        -0.3,
        ("yellowbeachball", "greenfootball", "orange", "whitewool", "multicoloranimals", "spongymulticolor"),
    ),
    "softtoy": (
        "fabric",
        "irregular",
        -1.0,
        (
            "darkbrownbear",
            "brownbearredribbon",
            "whiteanddarkbrownbeanbear",
            "pinkrabbit",
            "creamhugmebear",
            "yellowhoneybear",
        ),
    ),
    "shoe": (
        "fabric",
        "irregular",
        0.2,
        (
            "greybootkarrimor",
            "roundsolembt",
            "lightblueandgreytrainer",
            "brownnolaces",
            "blueandwhitewithm",
            "greytrespass",
        ),
    ),
    "box": ("paper", "cuboid", 0.6, ("hst", "beagleboard", "terumo", "manfrotto", "measurement", "plainbrown")),
    "mug": (
        "glass",
        "cylinder",
        2.7,
        ("greenplain", "blueplain", "flowered", "blacksquared", "whiteroundhandle", "coffeecup"),
    ),
    "bottlefull": (
        "plastic",
        "bottle",
        1.5,
        ("buxton", "volvic", "gingerale", "coopsummerfruits", "ribena", "smallbuxton"),
    ),
    "bowl": (
        "glass",
        "sphere",
        2.6,
        ("lightblueandwhiteshallow", "whitesmall", "whitebig", "darkblue", "yellow", "blackstripes"),
    ),
    "can": (
        "metal",
        "cylinder",
        2.5,
        ("largeyellow", "pinkrhubarb", "pearhalves", "ambrosia", "condensedmilk", "smallham"),
    ),
}
_INSTANCE_COLOURS = (
    "red",
    "black",
    "white",
    "gray",
    "yellow",
    "green",
    "dark_blue",
    "light_blue",
    "brown",
    "pink",
    "orange",
    "multicolored",
)


def _template_row(name, family, shape, colour, diameter, log_k, asym, rng, spread) -> dict:
    row = {"category": name, "material": family}
    row.update(_draw_physics(family, rng, spread))
    row["stiffness"] = float(10 ** (log_k + rng.normal(0, 0.1 * spread)))
    row["diameter_mm"] = float(diameter * np.exp(rng.normal(0, 0.05 * spread)))
    row["thickness_mm"] = row["diameter_mm"]
    row["colour"], row["shape"], row["asymmetry"], row["name"] = colour, shape, float(asym), name
    return row


def _catalogue(kind: str, n_objects: int | None, rng: np.random.Generator, spread: float) -> tuple[list, list]:
    rows, ids = [], []
    if kind == "nico":
        n = n_objects or len(_NICO_OBJECTS)
        for j in range(n):
            name, fam, shape, colour, diam, log_k, asym = _NICO_OBJECTS[j % len(_NICO_OBJECTS)]
            variant = j // len(_NICO_OBJECTS)
            row = _template_row(name, fam, shape, colour, diam, log_k, asym, rng, spread)
            if variant:  # beyond the paper's 16: new objects of the same kinds (same category)
                row["name"] = f"{name}_{variant + 1}"
            rows.append(row)
            ids.append(row["name"])
    elif kind == "vhac":
        n = n_objects or 2 * len(_VHAC_KINDS)
        for j in range(n):
            kind_name, fam, shape, colours, diam, log_k, asym = _VHAC_KINDS[j % len(_VHAC_KINDS)]
            instance = j // len(_VHAC_KINDS)
            colour = colours[instance % len(colours)] if instance < len(colours) else _choice(rng, _INSTANCE_COLOURS)
            row = _template_row(kind_name, fam, shape, colour, diam, log_k, asym, rng, spread)
            row["name"] = f"{colour}_{kind_name}"
            rows.append(row)
            ids.append(f"{colour}_{kind_name}_{instance + 1:02d}")
    else:  # vt
        classes = list(_VT60)
        n = n_objects or 60
        n_classes = min(len(classes), n)
        per_class = max(1, n // n_classes)
        for c in classes[:n_classes]:
            fam, shape, log_k, instances = _VT60[c]
            for k in range(per_class):
                inst = instances[k] if k < len(instances) else f"instance{k + 1}"
                row = _template_row(
                    c, fam, shape, _choice(rng, _INSTANCE_COLOURS), 70, log_k, _SHAPE_ASYMMETRY[shape], rng, spread
                )
                row["name"] = f"{c}_{inst}"
                rows.append(row)
                ids.append(f"{c}_{k + 1:02d}_{inst}")
    return rows, ids


def make_objects(
    n_objects: int | None = 60,
    *,
    kind: str = "phac",
    families: tuple[str, ...] | list[str] | None = None,
    difficulty: str = DEFAULT_DIFFICULTY,
    random_state: int | None = 0,
) -> pd.DataFrame:
    """Generate a catalogue of ``n_objects`` PHAC-2-like objects with physical parameters and labels.

    Families are split in PHAC-2's proportions (16 foam, 12 plastic, 13 paper, 7 fabric, 5 organic,
    2 stone, 2 glass, 3 metal in 60), with at least one object of each when ``n_objects`` allows.
    Object ids read like PHAC-2's: ``"<colour>_<noun>_<family digit><counter>"``
    (``"yellow_soft_foam_103"``).

    Parameters
    ----------
    n_objects : int, optional
        Number of objects (``None``: the corpus' own size — 60 PHAC-2, 22 VHAC, 16 NICO, 60 VT).
    kind : {"phac", "vhac", "nico", "vt"}
        Which corpus' objects: PHAC-2-like objects with two flat sides; VHAC's grasped household
        objects (``category`` = kind of object); NICO's 16 objects (``category`` = the object);
        VT60's 10 classes × instances (``category`` = class, ``name`` = instance).
    families : sequence of str, optional
        Restrict to these families (default: all eight).
    difficulty : {"calibrated", "easy", "medium", "hard"}
        Scales how far objects of one family spread around its typical values, and how much graded
        labels overlap in their parameter (``grade_overlap``; 0 except in ``calibrated``).
    random_state : int, optional
        Seed; the same seed gives the same catalogue.

    Returns
    -------
    DataFrame, indexed by ``object_id``
        Columns ``name``, ``category`` (the family), ``material``, graded ``hardness`` (1–6),
        ``thermal_conductivity`` (1–6), ``roughness`` (1–4), ``texture`` (1–3, coarse to fine),
        ``colour``, ``shape``, then the physical parameters of the module docstring and
        ``colour_r/g/b``.
    """
    from ._physics import resolve_seed

    knobs = check_difficulty("medium" if difficulty == "calibrated" and kind != "phac" else difficulty)
    seed = resolve_seed(random_state)
    if kind not in ("phac", "vhac", "nico", "vt"):
        raise ValueError(f"kind must be 'phac', 'vhac', 'nico' or 'vt', got {kind!r}")
    if n_objects is not None and n_objects < 1:
        raise ValueError(f"n_objects must be >= 1, got {n_objects}")
    if kind != "phac":
        rng = np.random.default_rng([seed, 101, ("vhac", "nico", "vt").index(kind)])
        rows, ids = _catalogue(kind, n_objects, rng, knobs["spread"])
        return _finish(rows, ids, rng, knobs["grade_overlap"], seed)
    n_objects = 60 if n_objects is None else n_objects
    families = tuple(families) if families is not None else FAMILIES
    unknown = [f for f in families if f not in _FAMILY_PARAMS]
    if unknown:
        raise ValueError(f"unknown material families {unknown}; choose from {list(FAMILIES)}")
    rng = np.random.default_rng([seed, 101])
    rows, ids = [], []
    for family, count in family_counts(n_objects, families).items():
        for k in range(count):
            row = _row(family, rng, knobs["spread"])
            rows.append(row)
            ids.append(f"{row['name']}_{_FAMILY_CODE[family]}{k + 1:02d}")
    return _finish(rows, ids, rng, knobs["grade_overlap"], seed)
