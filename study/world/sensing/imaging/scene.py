"""The camera image of an intruder against the sky: background, target, optics blur, haze and sensor noise.

Intensities are 8-bit-scale digital numbers (DN, float32). The physical numbers and where they come from:

- Sky level ``SKY_DN = 170``: auto-exposure puts a daylight sky at about two thirds of the 8-bit range (an assumption
  of mid-range exposure; the detector below works on contrast, so only the noise-to-sky ratio matters).
- Haze: Koschmieder's law for a target seen against the horizon sky, apparent contrast
  ``C(R) = C0 exp(-3.912 R / V)`` with ``V`` the meteorological visibility (the distance at which contrast falls to
  the 2 % threshold; Koschmieder 1924, Middleton "Vision through the atmosphere", 1952). Default ``V = 20 km``
  ("clear" in the international visibility code, 20-50 km).
- Inherent contrast ``C0`` of an aircraft against the sky, ``(L_target - L_sky) / L_sky``: an assumption per class
  (``TargetClass``), -0.35 for a grey small UAV and -0.5 for a GA aircraft (airframes seen level against a bright
  sky are darker than it: shadowed undersides, windscreens, engine cowling). No measured value is cited: these and the
  noise level are the pipeline's free physical numbers, documented in ``docs/sensor.md``.
- Optics blur: a Gaussian point-spread function of sigma ``0.42 lambda N`` approximates the Airy disc
  (Zhang, Zerubia, Olivo-Marin, Applied Optics 46(10), 2007); at lambda 0.55 um, f/2.8 and 1.55 um pixels (a
  GoPro-class 1/2.3-inch sensor) it is 0.42 px; with defocus, compression and vibration we take ``BLUR_SIGMA_PX = 0.8``.
- Sensor noise: shot plus read noise, ``sigma^2 = READ_DN^2 + GAIN_DN * I``; ``READ_DN = 2``, ``GAIN_DN = 0.05``
  give 3.5 DN at the sky level (SNR 34 dB), the order of processed consumer video (EMVA 1288 data sheets of 1.55 um
  sensors give 35-40 dB at mid exposure before compression).
- Clouds (clutter background): a fractal brightness field, thresholded into cumulus-like cloud with soft edges;
  clouds are brighter than the clear sky (``CLOUD_DN``). Its spectrum is that of cloud radiance: ``f^-5/3``
  (Cahalan and Snider, Remote Sens. Environ. 28, 1989), steepening to about ``f^-3`` below the radiative smoothing
  scale of ~200 m (Marshak, Davis, Wiscombe, Cahalan, J. Geophys. Res. 100, 1995; Davis et al., J. Atmos. Sci. 54,
  1997), which at the 5-10 km of clouds behind a near-horizon intruder is 13-27 px (1.49 mrad/px): we take 20 px.
  Each octave of the field gets the variance that spectrum puts in it (``cloud_octave_amplitude``). (The first
  version gave each octave an amplitude ``wavelength^0.85``, an ``f^-2.7`` field: clouds smooth at the target's scale,
  almost invisible to the CMO filter, so clutter barely shortened detection.)

The target is an ellipse of the class's span (wide axis) and height, drawn by area coverage (16 x 16 sub-samples per
pixel), so sub-pixel targets keep their integrated signal and their exact centroid. The faithful classes
(``faithful_class``) draw instead the head-on silhouette of ``study.world.sensing.imaging.silhouette`` (the union of a
few
ellipses and rectangles) by the same coverage, PSF, haze and noise; their ``height_m`` is the equivalent height
(frontal area / span), so the statistical model's signal ``span x height x fx^2 / R^2`` is their frontal area in px^2.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from study.world.sensing.imaging import silhouette

SKY_DN = 170.0
CLOUD_DN = 235.0
BLUR_SIGMA_PX = 0.8
READ_DN = 2.0
GAIN_DN = 0.05
VISIBILITY_M = 20_000.0
KOSCHMIEDER = 3.912  # -ln(0.02): the 2 % contrast threshold of meteorological visibility
SUBSAMPLES = 16
CLOUD_LARGEST_PX = 1024  # octave wavelengths of the cloud field (px): fixed, so a window and a full frame match
CLOUD_SMALLEST_PX = 4
CLOUD_OCTAVE_EXPONENT = 1.0 / 3.0  # octave amplitude ~ wavelength^(1/3): the f^-5/3 spectrum (see ``sky``)
CLOUD_SMOOTHING_PX = 20.0  # radiative smoothing scale (~200 m) seen at ~7 km: below it the spectrum falls as f^-3
CLOUD_FIELD_STD = 1.14  # typical standard deviation of the summed octaves (measured), to normalize the field
BACKGROUNDS = ("blue_sky", "clutter")


@dataclass(frozen=True)
class TargetClass:
    """An intruder class as the camera sees it head-on: span (wide axis), height and inherent contrast; with
    ``parts`` it is drawn as that silhouette (``height_m`` then the equivalent height, area / span), else as the
    ellipse span x height."""

    name: str
    span_m: float
    height_m: float
    contrast: float  # inherent contrast C0 against the sky (negative: darker than the sky)
    parts: tuple[silhouette.Primitive, ...] = ()

    @property
    def frontal_area_m2(self) -> float:
        if self.parts:
            return silhouette.frontal_area_m2(self.parts)
        return math.pi / 4.0 * self.span_m * self.height_m


# Small fixed-wing UAV: 2.9 m span (the host_uav model), fuselage and wing head-on about 0.35 m high; a grey
# airframe, C0 = -0.35. Single-engine GA (Cessna 172): 11.0 m span, 2.7 m height (Cessna 172S pilot's operating
# handbook); head-on the fuselage, engine cowling and gear fill less than the bounding box, 1.5 m effective; C0 = -0.5.
SMALL_UAV = TargetClass("small_uav", 2.9, 0.35, -0.35)
GA_SINGLE = TargetClass("ga_single", 11.0, 1.5, -0.5)
TARGET_CLASSES = {c.name: c for c in (SMALL_UAV, GA_SINGLE)}


_FAITHFUL_PARTS = {"ga_single": silhouette.GA_SINGLE_PARTS, "small_uav": silhouette.SMALL_UAV_PARTS}


@functools.cache
def faithful_class(base_name: str) -> TargetClass:
    """The class ``base_name`` with its faithful head-on silhouette, same span and contrast: Cessna 172S 3.89 m^2,
    Aerosonde-class UAV 0.118 m^2 (the single ellipses: 13.0 and 0.80 m^2). Not in TARGET_CLASSES (which picks a
    class by span); built on first use (the area needs shapely)."""
    if base_name not in _FAITHFUL_PARTS:
        raise ValueError(f"faithful class: base must be one of {', '.join(_FAITHFUL_PARTS)}, got {base_name!r}")
    base, parts = TARGET_CLASSES[base_name], _FAITHFUL_PARTS[base_name]
    return TargetClass(
        base.name + "_faithful", base.span_m, silhouette.frontal_area_m2(parts) / base.span_m, base.contrast, parts
    )


def apparent_contrast(contrast: float, range_m: float, visibility_m: float = VISIBILITY_M) -> float:
    """Koschmieder: contrast against the horizon sky seen through ``range_m`` of haze."""
    return contrast * math.exp(-KOSCHMIEDER * range_m / visibility_m)


def cloud_octave_amplitude(wavelength_px: float) -> float:
    """Standard deviation of one octave of the cloud field. A power spectrum ``f^-beta`` puts a variance
    ``~ wavelength^(beta - 1)`` in each octave: amplitude ``wavelength^(1/3)`` for ``beta = 5/3`` above the smoothing
    scale, ``wavelength^1`` (``beta = 3``) below it, continuous at the break."""
    if wavelength_px >= CLOUD_SMOOTHING_PX:
        return wavelength_px**CLOUD_OCTAVE_EXPONENT
    return CLOUD_SMOOTHING_PX**CLOUD_OCTAVE_EXPONENT * (wavelength_px / CLOUD_SMOOTHING_PX)


def cloud_field(width_px: int, height_px: int, rng: np.random.Generator) -> np.ndarray:
    """The fractal field the clouds are thresholded from (about unit standard deviation): octaves from
    ``CLOUD_LARGEST_PX`` down to ``CLOUD_SMALLEST_PX``, each a random grid of that spacing, interpolated, with the
    amplitude of its share of the spectrum."""
    field = np.zeros((height_px, width_px), np.float32)
    wavelength = CLOUD_LARGEST_PX
    while wavelength >= CLOUD_SMALLEST_PX:
        grid = rng.standard_normal((height_px // wavelength + 2, width_px // wavelength + 2)).astype(np.float32)
        up = cv2.resize(grid, (grid.shape[1] * wavelength, grid.shape[0] * wavelength), interpolation=cv2.INTER_CUBIC)
        field += up[:height_px, :width_px] * np.float32(cloud_octave_amplitude(wavelength))
        wavelength //= 2
    return field / np.float32(CLOUD_FIELD_STD * cloud_octave_amplitude(CLOUD_LARGEST_PX))


def sky(width_px: int, height_px: int, background: str, rng: np.random.Generator) -> np.ndarray:
    """Noise-free background image (DN, float32): a smooth blue sky, or the same with fractal clouds."""
    if background not in BACKGROUNDS:
        raise ValueError(f"background must be one of {', '.join(BACKGROUNDS)}, got {background!r}")
    # A gentle vertical gradient (brighter towards the horizon), 10 DN over the image.
    rows = np.linspace(-5.0, 5.0, height_px, dtype=np.float32)[:, None]
    image = np.broadcast_to(SKY_DN + rows, (height_px, width_px)).astype(np.float32)
    if background == "blue_sky":
        return image
    field = cloud_field(width_px, height_px, rng)
    cover = 1.0 / (1.0 + np.exp(-(field - 0.25) * 5.0))  # soft-edged clouds over about 40 % of the sky
    return image + (CLOUD_DN - SKY_DN) * cover.astype(np.float32)


def coverage_patch(
    u_px: float, v_px: float, width_px: float, height_px: float, angle_rad: float, blur_sigma_px: float = 0.0
):
    """Area coverage of an ellipse centred at (u, v) (full axes ``width_px`` x ``height_px``, wide axis rotated by
    ``angle_rad`` from the image u axis), seen through a Gaussian PSF of ``blur_sigma_px``, integrated over pixels.
    Returns (patch, u0, v0); patch[0, 0] is pixel (u0, v0), and pixel (i, j) covers [i, i + 1) x [j, j + 1).

    The PSF acts before pixel sampling, as optics do: the ellipse is drawn on a 16 x 16 sub-pixel grid, blurred
    there, then averaged over each pixel, so the pixel image keeps the exact centroid of a sub-pixel target.
    """
    half = 0.5 * max(width_px, height_px) + 3.0 * blur_sigma_px + 1.0
    u0, v0 = math.floor(u_px - half), math.floor(v_px - half)
    n_u = math.floor(u_px + half) - u0 + 1
    n_v = math.floor(v_px + half) - v0 + 1
    offsets = (np.arange(SUBSAMPLES) + 0.5) / SUBSAMPLES
    su = (u0 + np.arange(n_u)[:, None] + offsets[None, :]).ravel() - u_px
    sv = (v0 + np.arange(n_v)[:, None] + offsets[None, :]).ravel() - v_px
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    a2, b2 = (0.5 * max(width_px, 1e-6)) ** 2, (0.5 * max(height_px, 1e-6)) ** 2
    du, dv = su[None, :], sv[:, None]
    x = c * du + s * dv
    y = -s * du + c * dv
    fine = ((x * x / a2 + y * y / b2) <= 1.0).astype(np.float32)
    if blur_sigma_px > 0.0:
        sigma = blur_sigma_px * SUBSAMPLES
        fine = cv2.GaussianBlur(fine, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_CONSTANT)
    cover = fine.reshape(n_v, SUBSAMPLES, n_u, SUBSAMPLES).mean(axis=(1, 3))
    return cover.astype(np.float32), u0, v0


def silhouette_coverage_patch(
    u_px: float,
    v_px: float,
    parts: tuple[silhouette.Primitive, ...],
    px_per_m: float,
    angle_rad: float,
    blur_sigma_px: float = 0.0,
):
    """As ``coverage_patch``, for a silhouette whose reference point is at (u, v), scaled by ``px_per_m`` and turned
    by ``angle_rad`` (as the ellipse: positive turns the image u axis towards v). Each primitive's mask is evaluated
    on the sub-samples of its own bounding box and ORed in: overlaps count once (the union), coverage <= 1."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    pieces = []
    for p in parts:
        # Centre in the image (z up in the body is -v), the primitive's own angle counter-clockwise as seen.
        pu = u_px + px_per_m * (c * p.x_m + s * p.z_m)
        pv = v_px + px_per_m * (s * p.x_m - c * p.z_m)
        a = angle_rad - p.angle_rad
        w, h = p.width_m * px_per_m, p.height_m * px_per_m
        ca, sa = math.cos(a), math.sin(a)
        hu = 0.5 * (abs(ca) * w + abs(sa) * h)
        hv = 0.5 * (abs(sa) * w + abs(ca) * h)
        pieces.append((p.kind, pu, pv, w, h, ca, sa, hu, hv))
    pad = 3.0 * blur_sigma_px + 1.0
    u0 = math.floor(min(q[1] - q[7] for q in pieces) - pad)
    v0 = math.floor(min(q[2] - q[8] for q in pieces) - pad)
    n_u = math.floor(max(q[1] + q[7] for q in pieces) + pad) - u0 + 1
    n_v = math.floor(max(q[2] + q[8] for q in pieces) + pad) - v0 + 1
    fine = np.zeros((n_v * SUBSAMPLES, n_u * SUBSAMPLES), np.float32)
    for kind, pu, pv, w, h, ca, sa, hu, hv in pieces:
        # Sub-sample k of the fine grid sits at u0 + (k + 0.5) / SUBSAMPLES.
        k0 = max(0, math.floor((pu - hu - u0) * SUBSAMPLES - 0.5))
        k1 = min(fine.shape[1], math.ceil((pu + hu - u0) * SUBSAMPLES + 0.5) + 1)
        m0 = max(0, math.floor((pv - hv - v0) * SUBSAMPLES - 0.5))
        m1 = min(fine.shape[0], math.ceil((pv + hv - v0) * SUBSAMPLES + 0.5) + 1)
        du = (u0 + (np.arange(k0, k1) + 0.5) / SUBSAMPLES - pu)[None, :]
        dv = (v0 + (np.arange(m0, m1) + 0.5) / SUBSAMPLES - pv)[:, None]
        x = ca * du + sa * dv
        y = -sa * du + ca * dv
        if kind == "ellipse":
            inside = (x * x / (0.5 * w) ** 2 + y * y / (0.5 * h) ** 2) <= 1.0
        else:
            inside = (np.abs(x) <= 0.5 * w) & (np.abs(y) <= 0.5 * h)
        region = fine[m0:m1, k0:k1]
        region[inside] = 1.0
    if blur_sigma_px > 0.0:
        sigma = blur_sigma_px * SUBSAMPLES
        fine = cv2.GaussianBlur(fine, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_CONSTANT)
    cover = fine.reshape(n_v, SUBSAMPLES, n_u, SUBSAMPLES).mean(axis=(1, 3))
    return cover.astype(np.float32), u0, v0


def add_target(
    image: np.ndarray,
    origin_uv: tuple[int, int],
    u_px: float,
    v_px: float,
    size_px: tuple[float, float],
    contrast: float,
    angle_rad: float = 0.0,
    blur_sigma_px: float = BLUR_SIGMA_PX,
    shape: tuple[tuple[silhouette.Primitive, ...], float] | None = None,
) -> None:
    """Draw the (blurred) target in place into ``image``, whose pixel [0, 0] is image pixel ``origin_uv``.

    The target replaces the sky it covers by ``L_sky (1 + C)``: ``I += C * B * coverage``, with ``B`` the (smooth)
    sky under it; ``image`` holds the blurred, noise-free background. ``shape`` = (parts, px per m): draw that
    silhouette instead of the ellipse ``size_px``.
    """
    if shape is None:
        cover, u0, v0 = coverage_patch(u_px, v_px, size_px[0], size_px[1], angle_rad, blur_sigma_px)
    else:
        cover, u0, v0 = silhouette_coverage_patch(u_px, v_px, shape[0], shape[1], angle_rad, blur_sigma_px)
    ou, ov = origin_uv
    i0, j0 = u0 - ou, v0 - ov
    h, w = image.shape
    ci0, cj0 = max(0, -i0), max(0, -j0)
    ci1, cj1 = min(cover.shape[1], w - i0), min(cover.shape[0], h - j0)
    if ci1 <= ci0 or cj1 <= cj0:
        return
    region = image[j0 + cj0 : j0 + cj1, i0 + ci0 : i0 + ci1]
    region += contrast * region * cover[cj0:cj1, ci0:ci1]


def blur(image: np.ndarray, sigma_px: float = BLUR_SIGMA_PX) -> np.ndarray:
    """The optics' point-spread function (Gaussian) on the background, edges replicated."""
    if sigma_px <= 0.0:
        return image
    return cv2.GaussianBlur(image, (0, 0), sigmaX=sigma_px, sigmaY=sigma_px, borderType=cv2.BORDER_REPLICATE)


def add_noise(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Shot plus read noise, quantized to whole DN and clipped to 8 bits (as the camera delivers it).

    The normals come from OpenCV's generator (several times faster than numpy's on a full frame), seeded from
    ``rng`` every frame, so a seed still reproduces a run."""
    sigma = cv2.sqrt(image * np.float32(GAIN_DN) + np.float32(READ_DN**2))
    noise = np.empty_like(image, dtype=np.float32)
    cv2.setRNGSeed(int(rng.integers(0, 2**31 - 1)))
    cv2.randn(noise, 0.0, 1.0)
    noisy = image + sigma * noise
    np.rint(noisy, out=noisy)
    return np.clip(noisy, 0.0, 255.0, out=noisy)


def target_size_px(target: TargetClass, range_m: float, fx_px: float) -> tuple[float, float]:
    """Projected (width, height) in px of the target seen head-on at ``range_m`` (small-angle pinhole)."""
    return target.span_m / range_m * fx_px, target.height_m / range_m * fx_px


def target_shape(target: TargetClass, range_m: float, fx_px: float):
    """``render``'s ``shape`` for the target at ``range_m``: (parts, px per m), or None for the ellipse."""
    return (target.parts, fx_px / range_m) if target.parts else None


def render(
    background: np.ndarray,
    origin_uv: tuple[int, int],
    target_px: tuple[float, float] | None,
    size_px: tuple[float, float],
    contrast: float,
    rng: np.random.Generator | None,
    angle_rad: float = 0.0,
    blur_sigma_px: float = BLUR_SIGMA_PX,
    background_blurred: bool = False,
    shape: tuple[tuple[silhouette.Primitive, ...], float] | None = None,
) -> np.ndarray:
    """One camera frame of the region ``background`` (noise-free sky, origin ``origin_uv`` in the full image):
    the target at ``target_px`` (None: no target), blurred, with sensor noise if ``rng`` is given.
    ``background_blurred``: the background already went through the PSF (a panorama blurred once); ``shape``
    (``target_shape``): a silhouette instead of the ellipse ``size_px``."""
    image = background.astype(np.float32, copy=True)
    if not background_blurred:
        image = blur(image, blur_sigma_px)
    if target_px is not None:
        add_target(image, origin_uv, target_px[0], target_px[1], size_px, contrast, angle_rad, blur_sigma_px, shape)
    return add_noise(image, rng) if rng is not None else image
