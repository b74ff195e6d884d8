"""Head-on silhouettes of the intruder classes, built from a few primitives (ellipses and rectangles).

The image pipeline's default classes draw one ellipse of span x height (``scene.TargetClass``); that is what the
profile ``realistic`` was calibrated on. A faithful silhouette concentrates most of the frontal area in a compact
fuselage blob and spreads the rest along a thin wing line, which a small-target CMO detector sees differently.

Coordinates in metres as the camera sees the aircraft head-on: ``x`` to the right in the image, ``z`` up, origin
the aircraft's reference point (the pixel the geometry projects; the centre of gravity for the Cessna, the pod centre
for the small UAV). A primitive's ``angle_rad`` turns its wide axis counter-clockwise as seen (right end up).
Where primitives overlap the silhouette is their union (``frontal_polygon``: shapely; the renderer ORs the masks).

Tags on the numbers: [POH] Cessna 172S Information Manual / pilot's operating handbook (span 36 ft 1 in, overall
height 8 ft 11 in, wing area 174 ft^2); [TCDS] FAA type certificate data sheet 3A12 (main tyres 6.00-6, nose
5.00-5); [JSB] JSBSim 1.3.3's bundled c172p.xml, the model our ``aircraft/c172p`` copies (gear contacts y = +-43 in,
z = -15.5 in; CG z = 36.5 in; wing-tip contacts z = 59.4 in: so the wing's reference line is 1.90 m and the CG
1.32 m above the ground line, the main-gear track 2.18 m); [NACA] the C172 wing section NACA 2412 (12 % thick), root
chord 1.63 m; [JANE] figures quoted for the C172 from Jane's All the World's Aircraft (dihedral 1 deg 44 min,
tailplane span 3.45 m) that we could not check against the book in the sources available here; [TYRE] the nominal
tyre sizes: a 6.00-6 is 6.00 in (0.152 m) wide, about 17.5 in (0.44 m) outside diameter, a 5.00-5 5.00 in
(0.127 m) x about 14 in (0.36 m) (the diameters from tyre data books, not checked here); [BM] Beard and McLain,
Small Unmanned Aircraft (2012), App. E, Aerosonde: span 2.8956 m, mean chord 0.18994 m (as
``aircraft/host_uav/host_uav.xml``; the Aerosonde Mk 2's published span is 2.9 m); [EST] our estimate from
published three-view drawings and photographs, not a measured figure (``docs/sensor.md`` says which matter most).

Frontal areas (the union): Cessna 172S 3.894 m^2 (wing 1.94, cabin and cowling 1.18; beyond those, tailplane and
fin 0.29, struts 0.24, gear 0.27; overlaps counted once), Aerosonde-class UAV 0.118 m^2 (wing 0.081, pod 0.031,
V tail 0.009). The propeller disc is left out of both (a spinning blade covers a pixel a few % of the time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely import affinity
from shapely.geometry import Point, box
from shapely.ops import unary_union

KINDS = ("ellipse", "rectangle")


@dataclass(frozen=True)
class Primitive:
    """An ellipse or rectangle of full ``width_m`` x ``height_m`` centred at (``x_m``, ``z_m``), turned by
    ``angle_rad`` (counter-clockwise as seen)."""

    kind: str
    width_m: float
    height_m: float
    x_m: float
    z_m: float
    angle_rad: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"primitive {self.name!r}: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if not (self.width_m > 0.0 and self.height_m > 0.0):
            raise ValueError(f"primitive {self.name!r}: width_m and height_m must be > 0")


def bar(name: str, x0: float, z0: float, x1: float, z1: float, thickness_m: float) -> Primitive:
    """A thin rectangle from (x0, z0) to (x1, z1): a strut, a gear leg, a half-wing."""
    return Primitive(
        "rectangle",
        math.hypot(x1 - x0, z1 - z0),
        thickness_m,
        0.5 * (x0 + x1),
        0.5 * (z0 + z1),
        math.atan2(z1 - z0, x1 - x0),
        name,
    )


def mirrored(parts: tuple[Primitive, ...]) -> tuple[Primitive, ...]:
    """The right-hand parts and their mirror images (the left side)."""
    return parts + tuple(
        Primitive(p.kind, p.width_m, p.height_m, -p.x_m, p.z_m, -p.angle_rad, p.name + "_left") for p in parts
    )


# shapely is imported where the geometry is computed, not with the module: the default (ellipse) classes' pipeline
# then runs with exactly the modules it was calibrated with (an extra extension module shifts memory alignment,
# which moves the HMM statistic by 1e-15 through OpenCV's vectorized paths; images are unaffected either way).
def primitive_polygon(p: Primitive, vertices: int = 1440):
    """The primitive as a shapely polygon (an ellipse by ``vertices`` points: area within 3e-6 of pi a b)."""
    if p.kind == "rectangle":
        shape = box(-0.5 * p.width_m, -0.5 * p.height_m, 0.5 * p.width_m, 0.5 * p.height_m)
    else:
        shape = affinity.scale(Point(0.0, 0.0).buffer(1.0, quad_segs=vertices // 4), 0.5 * p.width_m, 0.5 * p.height_m)
    return affinity.translate(affinity.rotate(shape, p.angle_rad, origin=(0.0, 0.0), use_radians=True), p.x_m, p.z_m)


def frontal_polygon(parts: tuple[Primitive, ...]):
    """The silhouette: the union of its primitives."""
    return unary_union([primitive_polygon(p) for p in parts])


def frontal_area_m2(parts: tuple[Primitive, ...]) -> float:
    return float(frontal_polygon(parts).area)


# Cessna 172S head-on, heights above the ground line, then referred to the CG (1.32 m above it [JSB]).
_GA_CG_Z_M = 1.321  # (36.5 + 15.5) in [JSB]
_GA_WING_Z_M = 1.902  # (59.4 + 15.5) in [JSB]
_GA_WING_T_M = 0.12 * 16.17 / 11.0  # 12 % [NACA] of the mean chord, wing area 174 ft^2 / span 11.0 m [POH]: 0.176 m
_GA_DIHEDRAL = math.radians(1.0 + 44.0 / 60.0)  # [JANE]
_GA_HALF_SPAN_M = 5.50  # 36 ft 1 in / 2 [POH]
_GA_TRACK_HALF_M = 1.092  # 43 in [JSB]
_GA_CABIN_W_M = 1.10  # [EST] exterior: the cabin is 1.00 m wide inside at the shoulders (Cessna), plus doors/skin
_GA_BELLY_Z_M = 0.62  # [EST] so the cabin blob is 1.2 m tall from the belly to the wing root's underside


def _ga_parts() -> tuple[Primitive, ...]:
    roof = _GA_WING_Z_M - 0.5 * _GA_WING_T_M + 0.01  # the cabin reaches the wing's underside (1 cm overlap)
    cabin_h = roof - _GA_BELLY_Z_M
    tip_x = _GA_HALF_SPAN_M * math.cos(_GA_DIHEDRAL)
    tip_z = _GA_WING_Z_M + _GA_HALF_SPAN_M * math.sin(_GA_DIHEDRAL)
    right = (
        bar("wing", 0.0, _GA_WING_Z_M, tip_x, tip_z, _GA_WING_T_M),
        # Main gear: spring-steel leg [EST 5 cm seen head-on] from the belly's side to the axle, tyre 6.00-6.
        bar("main_leg", 0.45, _GA_BELLY_Z_M + 0.08, _GA_TRACK_HALF_M, 0.22, 0.05),
        Primitive("rectangle", 0.152, 0.44, _GA_TRACK_HALF_M, 0.22, 0.0, "main_tyre"),  # [TYRE], axle at r
        # Wing strut: streamlined tube [EST 5 cm thick], lower fuselage to the wing [EST 2.6 m out].
        bar("strut", 0.50, _GA_BELLY_Z_M + 0.15, 2.60, _GA_WING_Z_M - 0.09 + 2.60 * math.tan(_GA_DIHEDRAL), 0.05),
    )
    centre = (
        # Cabin and cowling: flat-topped above mid-height, rounded below (the cowling and belly) [EST].
        Primitive("rectangle", _GA_CABIN_W_M, 0.5 * cabin_h, 0.0, roof - 0.25 * cabin_h, 0.0, "cabin"),
        Primitive("ellipse", _GA_CABIN_W_M, cabin_h, 0.0, _GA_BELLY_Z_M + 0.5 * cabin_h, 0.0, "cowling_belly"),
        Primitive("rectangle", 0.127, 0.36, 0.0, 0.18, 0.0, "nose_tyre"),  # 5.00-5 [TCDS, TYRE]
        Primitive("rectangle", 0.07, 0.45, 0.0, 0.36 + 0.225, 0.0, "nose_strut"),  # oleo strut [EST]
        # Tailplane: 3.45 m [JANE], 9 cm thick [EST], at the tail cone's height [EST]; the cabin hides its middle.
        Primitive("rectangle", 3.45, 0.09, 0.0, 1.05, 0.0, "tailplane"),
        # Fin: up to the overall height 2.72 m [POH], 10 cm thick [EST]; only the part above the wing shows.
        Primitive("rectangle", 0.10, 2.72 - 1.30, 0.0, 0.5 * (2.72 + 1.30), 0.0, "fin"),
    )
    parts = centre + mirrored(right)
    return tuple(
        Primitive(p.kind, p.width_m, p.height_m, p.x_m, p.z_m - _GA_CG_Z_M, p.angle_rad, p.name) for p in parts
    )


# Aerosonde-class small UAV head-on (origin the fuselage pod's centre): a high wing on the pod, an inverted V tail on
# the boom behind it; the pusher propeller is left out (a spinning disc, almost transparent), as the Cessna's is.
_UAV_SPAN_M = 2.8956  # [BM]
_UAV_WING_T_M = 0.15 * 0.18994  # [EST] a 15 % section on the mean chord [BM]: 0.028 m
_UAV_POD_W_M, _UAV_POD_H_M = 0.18, 0.22  # [EST] the Aerosonde's pod, from photographs against its 2.9 m span


def _uav_parts() -> tuple[Primitive, ...]:
    wing_z = 0.5 * _UAV_POD_H_M - 0.5 * _UAV_WING_T_M  # on top of the pod
    tail = math.radians(40.0)  # [EST] inverted V, 40 deg below the horizontal
    right = (
        bar("vtail", 0.0, -0.03, 0.30 * math.cos(tail), -0.03 - 0.30 * math.sin(tail), 0.015),  # [EST] 30 cm x 1.5 cm
    )
    centre = (
        Primitive("rectangle", _UAV_SPAN_M, _UAV_WING_T_M, 0.0, wing_z, 0.0, "wing"),
        Primitive("ellipse", _UAV_POD_W_M, _UAV_POD_H_M, 0.0, 0.0, 0.0, "pod"),
    )
    return centre + mirrored(right)


GA_SINGLE_PARTS = _ga_parts()
SMALL_UAV_PARTS = _uav_parts()
