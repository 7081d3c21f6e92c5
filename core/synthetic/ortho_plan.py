"""The ortho's scene plan: everything that does not depend on the tile, built once per
render — buildings with their roofs, tree crowns, cast shadows of one sun, the exposure of a
mosaic of drone images, and the pixel grain — with the colours and sizes both halves use.

ortho.py renders the plan window by window.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

from ..raster_io import Grid
from .style import OrthoStyle


@dataclass(frozen=True)
class Sun:
    """Where the sun stands: its unit vector and a shadow's ground offset per metre of height."""
    azimuth: float        # radians from north, clockwise
    elevation: float

    @property
    def vec(self):
        a, e = self.azimuth, self.elevation
        return np.array([math.sin(a) * math.cos(e), math.cos(a) * math.cos(e), math.sin(e)])

    @property
    def step(self):
        return -self.vec[:2] / math.tan(self.elevation)


# the demo's late-morning sun, south-south-east
SUN_DEFAULT = Sun(math.radians(OrthoStyle.sun_azimuth), math.radians(OrthoStyle.sun_elevation))
SUN_AZIMUTH, SUN_ELEVATION = SUN_DEFAULT.azimuth, SUN_DEFAULT.elevation
SUN = SUN_DEFAULT.vec
SHADOW_STEP = SUN_DEFAULT.step   # ground offset of a shadow per metre of height
SHADOW_TINT = np.array([0.39, 0.43, 0.51], np.float32)  # shade is lit by the blue sky only

ASPHALT, PAVER, KERB, SOIL = range(4)
GROUND_RGB = np.array([(98, 97, 95), (166, 160, 150), (190, 189, 184), (80, 70, 54)], np.float32)
PAINT_RGB = np.array([(0, 0, 0), (234, 234, 228), (232, 178, 40), (196, 50, 44)], np.float32)
GLASS_RGB = np.array((28, 33, 40), np.float32)
ROOF_RGB = [(148, 146, 140), (166, 163, 156), (128, 125, 119), (156, 150, 139), (136, 108, 90),
            (98, 112, 124), (110, 124, 106)]      # concrete greys, rusted and coated sheets
TANK_RGB = [(206, 206, 210), (70, 116, 166), (44, 44, 48)]   # steel, plastic, solar heater
CROWN_RGB = [(60, 88, 42), (72, 96, 46), (56, 80, 50), (82, 100, 54)]
POLE_RGB = np.array([(0, 0, 0), (156, 156, 158), (120, 120, 124), (86, 86, 92)], np.float32)

KERB_W = 0.18        # kerb stone seen from above
TILE_M = 0.3         # sidewalk tile size
TILE_SHIFT = 0.107   # tile joints off the pixel grid's round coordinates, as laid by hand
PARAPET_H = 0.5
CROWN_FRINGE = 0.3   # leaves reach this far past a crown's outline
SIGMAS = {"building": 0.07, "tree": 0.05, "small": 0.03, "contact": 0.12, "roof": 0.03}
OPTICS_SIGMA_PX = 0.55
TILE_MIN = 16
JPEG_BLOCK = 8       # JPEG codes 8 × 8 blocks, cut on the global pixel grid


# ---------------------------------------------------------------------------------------------
# Scene plan: everything that does not depend on the tile, built once per render.

@dataclass
class _Lot:
    """One building behind a façade: its leaned roof, the façade strip and roof clutter."""
    roof: object          # an x-aligned box
    facade: object        # an x-aligned box
    foot_y: float         # map y of the façade line
    lean: float           # roof displacement away from the road, metres
    height: float
    color: tuple
    wall_color: tuple
    sunny_facade: bool
    corrugated: bool
    clutter: list         # (polygon, rgb) on the roof
    clutter_shadows: list  # polygons


@dataclass
class _Crown:
    x: float
    y: float
    radius: float
    harmonics: list       # (cos, sin) parts of the outline's radius, k = 1, 2, ...
    color: np.ndarray
    outline: object       # polygon of the crown's edge


@dataclass
class _Plan:
    layout: object
    grid: Grid
    seed: int
    pad: int
    grain: object         # pixel grain of surfaces
    noise: object         # sensor noise
    leaves: object        # leaf-sized grain for crowns
    lots: list
    crowns: list
    cars: list            # (Box, front sign along its length axis)
    car_feet: list
    car_contacts: list    # the ground a car darkens right around it
    building_shadows: list
    tree_shadows: list
    small_shadows: list
    pits: list
    patch_edges: list     # sealed seams around each repair patch, as lay.patches
    crack_bands: list
    crack_cores: list
    pole_parts: list      # (polygon, POLE_RGB index)
    exposure: object
    sun: Sun
    look: OrthoStyle      # blur, exposure, white balance, JPEG
    ground_rgb: np.ndarray
    people: list          # (polygon, rgb) pedestrians seen from above
    free_rings: object    # _free_rings of a free layout, else None


CONCRETE_RGB = (150, 148, 142)   # weathered concrete: lighter than asphalt, greyed by traffic
PEOPLE_RGB = [(40, 40, 45), (180, 40, 40), (60, 80, 150), (200, 200, 190), (90, 70, 50)]


def _plan(layout, grid, seed):
    rng = np.random.default_rng([seed, 5150])   # a stream of its own: layout draws stay put
    style = getattr(layout, "style", None)
    look = style.ortho if style is not None else OrthoStyle()
    sun = Sun(math.radians(look.sun_azimuth), math.radians(look.sun_elevation))
    ground_rgb = GROUND_RGB.copy()
    if style is not None and style.surface.material == "concrete":
        ground_rgb[ASPHALT] = CONCRETE_RGB
    lots = [lot for wall in layout.walls for lot in _lots(layout, wall, rng, sun)]
    crowns = [_crown(t, rng) for t in layout.trees]
    cars = [(c, 1.0 if c.cy < layout.road_y else -1.0) for c in layout.ortho_cars]
    feet = [c.footprint() for c, _ in cars]
    crack_w = max(0.011, 0.55 * grid.dx)   # thinner than a pixel would vanish between centres
    return _Plan(
        layout=layout, grid=grid, seed=seed,
        pad=max(_pad(grid.dx, look.blur_px), JPEG_BLOCK if look.jpeg_quality else 0),
        grain=_Grain(seed, 0.6, specks=2.0), noise=_Grain(seed + 1, 0.6),
        leaves=_Grain(seed + 2, max(0.6, 0.04 / grid.dx)),
        lots=lots, crowns=crowns, cars=cars, car_feet=feet,
        car_contacts=[f.buffer(0.05) for f in feet],
        building_shadows=[_prism_shadow(_footprint(lot), lot.height, sun) for lot in lots],
        tree_shadows=[s for t, c in zip(layout.trees, crowns) for s in _tree_shadow(t, c, sun)],
        small_shadows=[_car_shadow(f, c.height, sun) for f, (c, _) in zip(feet, cars)]
        + [s for p in layout.poles for s in _pole_shadow(layout, p, sun)]
        + [_prism_shadow(Point(p.x, p.y).buffer(0.6 * p.radius, 12), p.height, sun)
           for p in layout.ortho_people],
        pits=[box(t.x - 0.6, t.y - 0.6, t.x + 0.6, t.y + 0.6) for t in layout.trees],
        patch_edges=[poly.boundary.buffer(0.025) for poly, _ in layout.patches],
        crack_bands=[c.buffer(2.5 * crack_w) for c in layout.cracks],
        crack_cores=[c.buffer(crack_w) for c in layout.cracks],
        pole_parts=[part for p in layout.poles for part in _pole_parts(layout, p)],
        exposure=_exposure(layout, grid, rng), sun=sun, look=look, ground_rgb=ground_rgb,
        people=[(Point(p.x, p.y).buffer(p.radius, 12), PEOPLE_RGB[i % len(PEOPLE_RGB)])
                for i, p in enumerate(layout.ortho_people)],
        free_rings=_free_rings(layout))


def _pad(cell, optics_px=OPTICS_SIGMA_PX):
    """Window margin covering the widest blur, in pixels."""
    widest = max(max(SIGMAS.values()) / cell, optics_px)
    return int(math.ceil(3 * widest)) + 2


def _lots(layout, wall, rng, sun):
    """Split a wall (an x-aligned façade box, as make_layout builds them) into buildings."""
    x0, y0, x1, y1 = layout.bounds
    side = 1.0 if wall.cy > layout.road_y else -1.0
    foot_y = wall.cy - side * wall.width / 2
    far_y = (y1 if side > 0 else y0) + side * 2.0   # buildings run on past the scene's edge
    xa, xb = wall.cx - wall.length / 2, wall.cx + wall.length / 2
    cuts = [xa]
    while xb - cuts[-1] > 13.0:
        cuts.append(cuts[-1] + rng.uniform(4.5, 10.0))
    cuts.append(xb)
    return [_lot(a, b, foot_y, far_y, side, wall, rng, sun) for a, b in zip(cuts[:-1], cuts[1:])]


def _lot(a, b, foot_y, far_y, side, wall, rng, sun):
    height = wall.height * rng.uniform(0.8, 1.25)
    lean = 0.035 * height   # relief displacement of a central-perspective image, kept small
    roof = box(a, min(foot_y, far_y) + side * lean, b, max(foot_y, far_y) + side * lean)
    facade = box(a, min(foot_y, foot_y + side * lean), b, max(foot_y, foot_y + side * lean))
    color = ROOF_RGB[rng.integers(len(ROOF_RGB))]
    lot = _Lot(roof, facade, foot_y, lean, height, color, wall.color, side > 0,
               bool(rng.random() < 0.3), [], [])
    _roof_clutter(lot, side, rng, sun)
    return lot


def _roof_clutter(lot, side, rng, sun):
    """Parapet, stair house, water tanks and AC units, with the shadows they cast on the roof."""
    inner = lot.roof.buffer(-0.22, join_style="mitre")
    lot.clutter.append((lot.roof.difference(inner), _scaled(lot.color, 1.15)))
    lot.clutter_shadows.append(inner.difference(affinity.translate(inner,
                                                                   *sun.step * PARAPET_H)))
    xa, _, xb, _ = inner.bounds
    near_y = lot.foot_y + side * (lot.lean + 1.2)    # keep clutter on the part inside the scene
    y_lo, y_hi = sorted((near_y, near_y + side * 14.0))

    def spot(margin):
        # a roof narrower than twice the margin takes its objects on its middle line
        return (rng.uniform(*_inside(xa, xb, margin)), rng.uniform(*_inside(y_lo, y_hi, margin)))

    if xb - xa > 6.0 and rng.random() < 0.6:
        x, y = spot(2.0)
        _roof_object(lot, box(x - 1.2, y - 1.5, x + 1.2, y + 1.5), 2.6, _scaled(lot.color, 1.2),
                     sun)
    for _ in range(rng.integers(0, 3)):
        x, y = spot(1.0)
        _roof_object(lot, Point(x, y).buffer(rng.uniform(0.45, 0.7), 24), 1.3,
                     TANK_RGB[rng.integers(len(TANK_RGB))], sun)
    for _ in range(rng.integers(0, 4)):
        x, y = spot(0.8)
        _roof_object(lot, box(x - 0.45, y - 0.3, x + 0.45, y + 0.3), 0.6, (198, 198, 194), sun)


def _inside(lo, hi, margin):
    """(low, high) of the span `margin` inside lo..hi, or its middle when it is narrower."""
    return (lo + margin, hi - margin) if hi - lo >= 2 * margin else ((lo + hi) / 2,) * 2


def _scaled(rgb, factor):
    return tuple(min(255.0, factor * c) for c in rgb)


def _roof_object(lot, geom, height, rgb, sun):
    lot.clutter.append((geom, rgb))
    lot.clutter_shadows.append(_prism_shadow(geom, height, sun).difference(geom))


def _footprint(lot):
    """Ground footprint of a lot: the roof moved back onto the façade line."""
    outward = math.copysign(1.0, lot.roof.centroid.y - lot.foot_y)
    return affinity.translate(lot.roof, 0.0, -outward * lot.lean)


def _prism_shadow(foot, height, sun=SUN_DEFAULT):
    """Ground shadow of a vertical prism standing on `foot`."""
    return unary_union([foot, affinity.translate(foot, *sun.step * height)]).convex_hull


def _car_shadow(foot, height, sun):
    """A car's rounded body throws a shadow smaller and rounder than its box."""
    rounded = foot.buffer(-0.25).buffer(0.2)
    return _prism_shadow(rounded, 0.8 * height, sun).difference(foot)


def _crown(tree, rng):
    # outline harmonics k = 1..6 of the relative radius; k = 1 would only move the crown
    harmonics = [(0.0, 0.0)] + [tuple(rng.normal(0.0, 0.09 / math.sqrt(k), 2))
                                for k in range(2, 7)]
    color = np.array(CROWN_RGB[rng.integers(len(CROWN_RGB))], np.float32) * rng.uniform(0.9, 1.1)
    angles = np.linspace(0.0, 2 * math.pi, 73)[:-1]
    radius = tree.crown_r * _crown_profile(harmonics, np.cos(angles), np.sin(angles))
    outline = Polygon(np.column_stack([tree.x + radius * np.cos(angles),
                                       tree.y + radius * np.sin(angles)]))
    return _Crown(tree.x, tree.y, tree.crown_r, harmonics, color, outline)


def _crown_profile(harmonics, c, s):
    """Relative crown radius in the direction (c, s) = (cos θ, sin θ), by multiplication only."""
    out = np.ones_like(c)
    ck, sk = np.ones_like(c), np.zeros_like(c)
    for a, b in harmonics:
        ck, sk = ck * c - sk * s, sk * c + ck * s   # cos kθ, sin kθ for the next k
        out += a * ck + b * sk
    return np.clip(out, 0.6, 1.4)


def _tree_shadow(tree, crown, sun):
    """Crown shadow (the outline stretched along the sun, moved by its height) and trunk."""
    step = sun.step
    angle = math.degrees(math.atan2(step[1], step[0]))
    centred = affinity.translate(crown.outline, -tree.x, -tree.y)
    along = affinity.rotate(centred, -angle, origin=(0, 0))
    stretched = affinity.scale(along, 1.0 / math.sin(sun.elevation), 1.0, origin=(0, 0))
    dx, dy = step * tree.crown_z
    crown_shadow = affinity.translate(affinity.rotate(stretched, angle, origin=(0, 0)),
                                      tree.x + dx, tree.y + dy)
    top = step * (tree.crown_z - 0.5 * tree.crown_r)
    trunk = LineString([(tree.x, tree.y), (tree.x + top[0], tree.y + top[1])]).buffer(
        tree.trunk_r)
    return [crown_shadow, trunk]


def _pole_arm(layout, pole):
    """A street lamp's arm and head reaching over the road, at the pole's top."""
    toward = -1.0 if pole.y > layout.road_y else 1.0
    tip = pole.y + toward * 1.6
    arm = LineString([(pole.x, pole.y), (pole.x, tip)]).buffer(0.04, cap_style="flat")
    head = LineString([(pole.x, tip), (pole.x, tip + toward * 0.55)]).buffer(0.13,
                                                                            cap_style="flat")
    return [arm, head]


def _pole_parts(layout, pole):
    arm, head = _pole_arm(layout, pole)
    return [(arm, 2), (head, 3), (Point(pole.x, pole.y).buffer(pole.radius, 16), 1)]


def _pole_shadow(layout, pole, sun):
    top = sun.step * pole.height
    shaft = LineString([(pole.x, pole.y), (pole.x + top[0], pole.y + top[1])]).buffer(
        pole.radius)
    return [shaft] + [affinity.translate(g, *top) for g in _pole_arm(layout, pole)]


# ---------------------------------------------------------------------------------------------
# Exposure: a mosaic of drone images, each with its own gain and colour balance.

@dataclass
class _Exposure:
    seams_x: list          # per seam crossing the road: its map x at every grid row
    seam_y: np.ndarray     # the seam along the road: its map y at every grid column
    gain: np.ndarray       # (images, 3)
    drift: np.ndarray      # (3,) gain change across the scene (light changing over the flight)
    centre: tuple
    drift_dir: tuple       # unit vector of the drift divided by the scene's half diagonal


def _exposure(layout, grid, rng):
    x0, y0, x1, y1 = layout.bounds
    rows_y = grid.y0 - (np.arange(grid.height) + 0.5) * grid.dy
    cols_x = grid.x0 + (np.arange(grid.width) + 0.5) * grid.dx
    n_x = max(1, int(round(layout.width / 35.0)))
    seams_x = [x0 + layout.width * (k + 0.5 + rng.uniform(-0.2, 0.2)) / n_x + _wiggle(rows_y, rng)
               for k in range(n_x)]
    seam_y = layout.road_y + rng.choice([-1, 1]) * rng.uniform(12.0, 20.0) + _wiggle(cols_x, rng)
    n_images = 2 * (n_x + 1)
    gain = rng.uniform(0.965, 1.035, (n_images, 1)) * rng.uniform(0.988, 1.012, (n_images, 3))
    angle = rng.uniform(0, 2 * math.pi)
    half = 0.5 * math.hypot(x1 - x0, y1 - y0)
    return _Exposure(seams_x, seam_y, gain.astype(np.float32),
                     np.array([0.09, 0.065, 0.04], np.float32), ((x0 + x1) / 2, (y0 + y1) / 2),
                     (math.cos(angle) / half, math.sin(angle) / half))


def _wiggle(t, rng):
    """A seamline's meander: two sines of random wavelength (stitching follows image content)."""
    out = np.zeros_like(t)
    for amp, wave in ((1.6, 23.0), (0.6, 6.5)):
        out += amp * np.sin(2 * math.pi * t / (wave * rng.uniform(0.8, 1.25)) + rng.uniform(0, 7))
    return out


class _Grain:
    """Pixel-scale noise, zero mean and unit variance, indexed by global pixel (row, col).

    value_noise at every pixel costs more than a whole tile's budget; two periodic noise tiles of
    co-prime sizes, summed, repeat only after 1021 × 1031 px and cost two gathers.
    """
    SIZES = (1021, 1031)

    def __init__(self, seed, blur_px, specks=0.0):
        rng = np.random.default_rng([seed, 77])
        self.tiles = [_periodic_noise(rng, n, blur_px) for n in self.SIZES]
        for t in self.tiles:   # a few light specks: aggregate stones, glints
            t += specks * np.maximum(t - 1.7, 0)

    def sample(self, rows, cols, offset=0):
        out = 0.0
        for t in self.tiles:
            n = t.shape[0]
            out = out + t.take((rows + offset) % n, axis=0).take((cols + 3 * offset) % n, axis=1)
        return out * np.float32(math.sqrt(0.5))


def _periodic_noise(rng, n, blur_px):
    noise = rng.standard_normal((n, n)).astype(np.float32)
    m = int(math.ceil(3 * blur_px)) + 1
    wrapped = cv2.GaussianBlur(np.pad(noise, m, mode="wrap"), (2 * m + 1, 2 * m + 1), blur_px)
    tile = wrapped[m:-m, m:-m]
    return (tile - tile.mean()) / tile.std()


def _free_rings(layout):
    """A free layout's paved polygon, its kerb's outer edge and the kerb foot's inner edge."""
    road = layout.free_road
    if road is None:
        return None
    return road, road.buffer(KERB_W), road.buffer(-0.03)
