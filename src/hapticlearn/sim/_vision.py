"""Images: the optical tactile sensor's shading of its deformed dome (paper 002) and object photos.

*Optical tactile* (BathTip-like): a camera at the base of an internally lit silicone hemisphere
films the shading of the membrane. A touch presses the dome into the local surface at a random
contact point — a flat face, a curved face (sphere or cylinder of the object's radius), an edge, a
corner, ribs or fibres, with probabilities that depend on the object class. The membrane takes the
shape of the intruding surface (smoothed by its 1 mm thickness); a soft object yields, so it
indents the dome less and blurs its own texture. Each pixel's brightness is the Lambertian sum of
eight LEDs on a ring at the dome's base, plus vignetting and camera noise.

*Camera*: an object's silhouette (from its shape, turntable angle and elevation) filled with its
colour, a surface texture whose contrast follows its roughness and whose grain follows its texture
wavelength, Lambertian shading from a light that moves between views, over a background whose tone
and gradient vary; transparent objects show the background through a tint, multicoloured ones
carry patches of three colours.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter

from ._objects import COLOURS

__all__ = ["TactileDome", "ObjectAppearance", "VT_CONTACT_FEATURES"]

#: Probabilities of the local feature under a touch, per VT60 class (flat, curved, edge, corner, ribs, fibres).
VT_CONTACT_FEATURES = {
    "stapler": (0.45, 0.10, 0.35, 0.10, 0.0, 0.0),
    "bottleempty": (0.05, 0.70, 0.05, 0.0, 0.20, 0.0),
    "ball": (0.0, 0.85, 0.0, 0.0, 0.05, 0.10),
    "softtoy": (0.05, 0.35, 0.0, 0.0, 0.0, 0.60),
    "shoe": (0.20, 0.30, 0.10, 0.0, 0.25, 0.15),
    "box": (0.60, 0.0, 0.30, 0.10, 0.0, 0.0),
    "mug": (0.05, 0.75, 0.15, 0.0, 0.05, 0.0),
    "bottlefull": (0.05, 0.70, 0.05, 0.0, 0.20, 0.0),
    "bowl": (0.05, 0.80, 0.15, 0.0, 0.0, 0.0),
    "can": (0.05, 0.45, 0.10, 0.0, 0.40, 0.0),
}
_FEATURES = ("flat", "curved", "edge", "corner", "ribs", "fibres")
_DOME_MM = 10.0
K_DOME = 1.0  # N/mm^1.5, the silicone membrane


class TactileDome:
    """Renders greyscale tactile images of one object (``size`` × ``size`` pixels, uint8)."""

    def __init__(self, obj: dict, category: str, size: int = 64) -> None:
        self.obj = obj
        self.size = size
        self.features = VT_CONTACT_FEATURES.get(category, (0.4, 0.4, 0.1, 0.05, 0.05, 0.0))
        lin = np.linspace(-1.0, 1.0, size)
        self.x, self.y = np.meshgrid(lin * _DOME_MM, lin * _DOME_MM)
        r2 = self.x**2 + self.y**2
        self.inside = r2 < (0.96 * _DOME_MM) ** 2
        self.z0 = np.sqrt(np.maximum(_DOME_MM**2 - r2, 0.0))
        angles = np.arange(8) * np.pi / 4
        self.leds = np.stack([np.cos(angles) * 0.9 * _DOME_MM, np.sin(angles) * 0.9 * _DOME_MM, np.full(8, 0.5)], 1)
        self.baseline = self._shade(self.z0)

    def _shade(self, z: np.ndarray) -> np.ndarray:
        gy, gx = np.gradient(z, self.y[:, 0], self.x[0])
        normal = np.stack([gx, gy, -np.ones_like(z)], -1)  # inward normal, towards the camera
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        point = np.stack([self.x, self.y, z], -1)
        light = np.zeros_like(z)
        for led in self.leds:
            d = led - point
            dist = np.linalg.norm(d, axis=-1)
            # the membrane is lit at grazing angles, so its brightness is steep in the normal's tilt
            light += np.maximum((normal * d).sum(-1) / dist, 0.0) ** 4 / (1.0 + (dist / _DOME_MM) ** 2)
        vignette = 1.0 - 0.35 * (self.x**2 + self.y**2) / _DOME_MM**2
        return np.where(self.inside, light * vignette, 0.0)

    def _surface(self, feature: str, rng: np.random.Generator) -> np.ndarray:
        theta = rng.uniform(0, np.pi)
        u = self.x * np.cos(theta) + self.y * np.sin(theta) + rng.normal(0, 2.0)
        v = -self.x * np.sin(theta) + self.y * np.cos(theta) + rng.normal(0, 2.0)
        radius = max(0.5 * self.obj["diameter_mm"], 8.0)
        if feature == "flat":
            s = np.zeros_like(u)
        elif feature == "curved":
            s = -(u**2 + (v**2 if self.obj["shape"] == "sphere" else 0.0)) / (2 * radius)
        elif feature == "edge":
            s = -0.9 * np.maximum(u, 0.0)
        elif feature == "corner":
            s = -0.9 * (np.maximum(u, 0.0) + np.maximum(v, 0.0))
        elif feature == "ribs":
            s = 0.25 * np.sin(2 * np.pi * u / 3.0) - (u**2) / (2 * radius)
        else:  # fibres: a fuzzy random relief
            s = gaussian_filter(rng.normal(0, 1.0, u.shape), 1.2) * 0.6
        # surface texture: roughness in µm → mm, grain from the texture wavelength
        grain = max(self.obj["texture_wavelength_mm"] / (2 * _DOME_MM / self.size), 0.6)
        tex = gaussian_filter(rng.normal(0, 1.0, u.shape), grain)
        tex *= self.obj["roughness_um"] * 1e-3 * 4.0 / (tex.std() or 1.0)
        return s + tex

    def touch(self, rng: np.random.Generator, noise: float) -> tuple[np.ndarray, str]:
        """One touch at a random contact point: the image and the local feature touched."""
        feature = _FEATURES[int(rng.choice(len(_FEATURES), p=np.asarray(self.features) / sum(self.features)))]
        surface = self._surface(feature, rng)
        depth = rng.uniform(1.0, 2.5)
        # a soft object takes part of the indentation itself and smooths its relief
        share = K_DOME / (K_DOME + self.obj["stiffness"])
        depth_dome = depth * (1.0 - share)
        if share > 0.2:
            surface = gaussian_filter(surface, 1.0 + 3.0 * share)
        plane = _DOME_MM - depth_dome + (surface - surface[self.inside].max())
        z = gaussian_filter(np.minimum(self.z0, np.maximum(plane, 0.0)), 0.8)
        img = self._shade(z)
        img = 40.0 + 180.0 * img / (self.baseline.max() or 1.0)
        img += rng.normal(0, 2.0 * noise, img.shape)
        img = np.where(self.inside, img, 15.0 + rng.normal(0, 1.0, img.shape))
        return np.clip(np.rint(img), 0, 255).astype(np.uint8), feature


def _silhouette(
    shape: str, obj: dict, u: np.ndarray, v: np.ndarray, azimuth: float, top: bool, blob: np.ndarray
) -> np.ndarray:
    scale = 0.35 + 0.35 * min(obj["diameter_mm"], 90.0) / 90.0
    if top:
        if shape in ("cylinder", "sphere", "bottle"):
            return u**2 + v**2 < scale**2
        if shape in ("cuboid", "flat"):
            depth = 0.35 if shape == "flat" else 0.8
            ur = u * np.cos(azimuth) + v * np.sin(azimuth)
            vr = -u * np.sin(azimuth) + v * np.cos(azimuth)
            return (np.abs(ur) < scale) & (np.abs(vr) < scale * depth)
    if shape == "sphere":
        return u**2 + (v - 0.1) ** 2 < scale**2
    if shape in ("cuboid", "flat"):
        depth = 0.35 if shape == "flat" else 0.8
        width = scale * (abs(np.cos(azimuth)) + depth * abs(np.sin(azimuth)))
        return (np.abs(u) < width) & (v > -0.75) & (v < 0.75)
    if shape == "cylinder":
        return (np.abs(u) < scale * 0.8) & (v > -0.7) & (v < 0.75)
    if shape == "bottle":
        body = (np.abs(u) < scale * 0.7) & (v > -0.2) & (v < 0.8)
        neck = (np.abs(u) < scale * 0.25) & (v > -0.8) & (v <= -0.2)
        return body | neck
    # irregular: a blob whose outline turns with the turntable
    phi = np.arctan2(v, u) - azimuth
    r = scale * (1.0 + sum(blob[k, 0] * np.cos((k + 2) * phi + blob[k, 1]) for k in range(blob.shape[0])))
    return np.hypot(u, v) < r


class ObjectAppearance:
    """What stays with an object across its photos: outline, surface texture, colours."""

    def __init__(self, obj: dict, seed: list[int], size: int = 64) -> None:
        fixed = np.random.default_rng(seed)
        self.obj = obj
        self.size = size
        self.blob = np.stack([fixed.uniform(0.05, 0.25, 3), fixed.uniform(0, 2 * np.pi, 3)], 1)
        grain = np.clip(obj["texture_wavelength_mm"] * 1.5, 0.5, 4.0)
        texture = gaussian_filter(fixed.normal(0, 1.0, (size, 2 * size)), grain, mode="wrap")
        self.texture = texture / (texture.std() or 1.0)
        palette = np.stack([np.array(COLOURS[c], float) for c in fixed.choice(list(COLOURS)[:18], 3)])
        lin = np.linspace(-1.0, 1.0, size)
        u, _ = np.meshgrid(lin, lin)
        patch = (gaussian_filter(fixed.normal(size=(size, size)), 4.0) > 0).astype(int) + (u > 0)
        self.multicolour = palette[patch]

    def photo(self, rng: np.random.Generator, *, azimuth: float, top: bool = False) -> np.ndarray:
        """One RGB photo (``size`` × ``size`` × 3, uint8) at a turntable ``azimuth`` (rad), from the side or above."""
        obj, size = self.obj, self.size
        lin = np.linspace(-1.0, 1.0, size)
        u, v = np.meshgrid(lin, lin)
        u = u + rng.normal(0, 0.04)
        v = v + rng.normal(0, 0.04)
        # background: a tone and a gradient that change between views
        tone = rng.uniform(110, 210) * np.array([1.0, rng.uniform(0.92, 1.02), rng.uniform(0.85, 1.0)])
        grad = rng.normal(0, 20.0) * lin[None, :, None] + rng.normal(0, 20.0) * lin[:, None, None]
        img = tone + grad
        mask = _silhouette(obj["shape"], obj, u, v, azimuth, top, self.blob)
        # texture, shifted with the turntable, contrast from roughness
        shift = int(round(azimuth / (2 * np.pi) * size)) % size
        tex = self.texture[:, shift : shift + size]
        contrast = 4.0 + 10.0 * np.clip(np.log10(obj["roughness_um"]) + 1.0, 0.0, 3.5)
        light = rng.uniform(0, 2 * np.pi)
        shading = 0.8 - 0.25 * (np.cos(light) * u + np.sin(light) * v)
        gain = rng.uniform(0.85, 1.15)
        if obj["colour"] == "multicolored":
            surface = self.multicolour
        else:
            surface = np.array([obj["colour_r"], obj["colour_g"], obj["colour_b"]], float)
        fill = surface * (shading * gain)[..., None] + contrast * tex[..., None]
        if obj["colour"] == "transparent":
            inner = np.roll(mask, 2, 0) & np.roll(mask, -2, 0) & np.roll(mask, 2, 1) & np.roll(mask, -2, 1)
            fill = 0.7 * img + 0.3 * fill + np.where(mask & ~inner, 60.0, 0.0)[..., None]
        img = np.where(mask[..., None], fill, img)
        img = img + rng.normal(0, 3.0, img.shape)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)
