"""UAV RGB orthophoto of a SceneLayout: what a 2 cm drone mosaic of the street looks like.

Draw order, bottom to top: ground (asphalt with lane wear, repairs and cracks; kerb; sidewalk
tiles; tree pits), paint, contact shadows under cars, cars, cast shadows of one sun (buildings,
trees, cars, poles), roofs with their clutter and the strip of façade their lean uncovers, tree
crowns, pole tops; then exposure (a smooth drift over the scene and per-image gains that step at
mosaic seams), sensor noise and a slight optical blur.

Tiles join without seams whatever the tile size: each tile is drawn on a window padded by the
widest blur, blurs run on 8-bit images (OpenCV's fixed-point Gaussian gives a pixel the same
value wherever the window lies), per-pixel maths is plain arithmetic (no vectorised sin or atan,
whose last bit may depend on an array's layout), and everything random is a function of map
coordinates (`noise.py`, evaluated on lattice nodes fixed to the global pixel grid) or, for
pixel-scale grain and sensor noise, of the global pixel index.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

from ..errors import InputError
from ..geom_raster import burn
from ..progress import NO_PROGRESS
from ..raster_io import Grid, RasterWriter
from .style import OrthoStyle
from .noise import fractal_noise, value_noise
from .paint import paint_rasters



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


def render_ortho(layout, path, cell=0.02, crs_wkt="", seed=0, progress=NO_PROGRESS, tile=2048):
    """Write an RGB uint8 GeoTIFF of `layout` at `cell` metres to `path`; return its Grid."""
    if not cell > 0:
        raise InputError(f"cell size {cell!r} must be a positive number of map units")
    if tile < TILE_MIN:
        raise InputError(f"tile size {tile!r} must be at least {TILE_MIN} pixels")
    grid = Grid.covering(layout.bounds, cell, crs_wkt)
    plan = _plan(layout, grid, seed)
    windows = list(grid.windows(tile))
    with RasterWriter(path, grid, bands=3) as out:
        for i, (col0, row0, cols, rows) in enumerate(windows):
            progress.step(i / len(windows))
            out.write(_render_window(plan, col0, row0, cols, rows), col0, row0)
        progress.step(1.0)
    return grid


def shadow_area(layout, seed=0):
    """Ground in cast shadow in the ortho of (layout, seed), as one geometry (hard edges)."""
    plan = _plan(layout, Grid.covering(layout.bounds, 1.0), seed)
    return unary_union(plan.building_shadows + plan.tree_shadows + plan.small_shadows)


def covered_area(layout, seed=0):
    """Ground the ortho does not show: roofs, façades, cars (with mirrors), crowns, poles."""
    plan = _plan(layout, Grid.covering(layout.bounds, 1.0), seed)
    parts = [lot.roof for lot in plan.lots] + [lot.facade for lot in plan.lots]
    parts += [foot.buffer(0.3) for foot in plan.car_feet]
    parts += [c.outline.buffer(CROWN_FRINGE) for c in plan.crowns]
    parts += [g for g, _ in plan.pole_parts]
    parts += [g.buffer(0.1) for g, _ in plan.people]
    return unary_union(parts)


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


CONCRETE_RGB = (168, 165, 158)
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
        return rng.uniform(xa + margin, xb - margin), rng.uniform(y_lo + margin, y_hi - margin)

    if xb - xa > 6.0 and rng.random() < 0.6:
        x, y = spot(2.0)
        _roof_object(lot, box(x - 1.2, y - 1.5, x + 1.2, y + 1.5), 2.6, _scaled(lot.color, 1.2), sun)
    for _ in range(rng.integers(0, 3)):
        x, y = spot(1.0)
        _roof_object(lot, Point(x, y).buffer(rng.uniform(0.45, 0.7), 24), 1.3,
                     TANK_RGB[rng.integers(len(TANK_RGB))], sun)
    for _ in range(rng.integers(0, 4)):
        x, y = spot(0.8)
        _roof_object(lot, box(x - 0.45, y - 0.3, x + 0.45, y + 0.3), 0.6, (198, 198, 194), sun)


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


# ---------------------------------------------------------------------------------------------
# Per-window machinery: the padded window, smooth fields, pixel grain, soft masks.

@dataclass
class _Window:
    grid: Grid            # the padded window as a grid (for burn and paint)
    rows: np.ndarray      # global row index of each window row
    cols: np.ndarray
    xs: np.ndarray        # map x of each column's centres
    ys: np.ndarray


def _window(full, col0, row0, cols, rows, pad):
    c = np.arange(col0 - pad, col0 + cols + pad)
    r = np.arange(row0 - pad, row0 + rows + pad)
    return _Window(full.window(col0 - pad, row0 - pad, c.size, r.size), r, c,
                   full.x0 + (c + 0.5) * full.dx, full.y0 - (r + 0.5) * full.dy)


def _slices(win, bounds):
    """Row and column slices of the window pixels whose centres lie in bounds, or None."""
    xmin, ymin, xmax, ymax = bounds
    c0, c1 = np.searchsorted(win.xs, [xmin, xmax])
    r0, r1 = np.searchsorted(-win.ys, [-ymax, -ymin])
    if c0 >= c1 or r0 >= r1:
        return None
    return slice(r0, r1), slice(c0, c1)


def _hits(win, geom):
    x0, y0, x1, y1 = win.grid.bounds
    gx0, gy0, gx1, gy1 = geom.bounds
    return gx0 <= x1 and gx1 >= x0 and gy0 <= y1 and gy1 >= y0


def _lattice_field(plan, win, spacing, fn):
    """fn(x, y) at nodes every ~`spacing` m of the global pixel grid, bilinear in between.

    The nodes belong to the whole grid, not to the window, so every tiling gives the same values.
    """
    grid = plan.grid
    k = max(1, int(round(spacing / grid.dx)))
    nr = np.arange(win.rows[0] // k, win.rows[-1] // k + 2)
    nc = np.arange(win.cols[0] // k, win.cols[-1] // k + 2)
    nodes = np.asarray(fn((grid.x0 + (nc * k + 0.5) * grid.dx)[None, :],
                          (grid.y0 - (nr * k + 0.5) * grid.dy)[:, None]), np.float32)
    jc, fc = np.divmod(win.cols - nc[0] * k, k)
    jr, fr = np.divmod(win.rows - nr[0] * k, k)
    fc, fr = (fc / k).astype(np.float32), (fr / k).astype(np.float32)[:, None]
    across = nodes[:, jc] * (1 - fc) + nodes[:, jc + 1] * fc
    return across[jr] * (1 - fr) + across[jr + 1] * fr


def _turned(fn, degrees):
    """fn on coordinates turned by `degrees`, so the noise lattice does not line up with roads."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return lambda x, y: fn(x * c - y * s, x * s + y * c)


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


def _soft(plan, win, geoms, sigma):
    """uint8 coverage (255 = full) of `geoms`, edges softened by a Gaussian of `sigma` metres."""
    mask = burn(win.grid, [(g, 255) for g in geoms])
    s = sigma / plan.grid.dx
    if s > 0.3 and mask.any():
        r = int(math.ceil(3 * s))
        mask = cv2.GaussianBlur(mask, (2 * r + 1, 2 * r + 1), s)
    return mask


@dataclass
class _Fields:
    macro: np.ndarray     # 12 m mottling of the surface
    mid: np.ndarray       # 1.6 m stains
    meso: np.ndarray      # 0.3 m blotches: asphalt, leaf clumps, sun flecks
    grain: np.ndarray     # pixel grain


def _fields(plan, win):
    s = plan.seed * 16
    return _Fields(
        macro=_lattice_field(plan, win, 0.3, lambda x, y: fractal_noise(x, y, 12.0, s + 1, 4)),
        mid=_lattice_field(plan, win, 0.12,
                           _turned(lambda x, y: fractal_noise(x, y, 1.6, s + 2, 2), 37.0)),
        meso=_lattice_field(plan, win, 0.06,
                            _turned(lambda x, y: value_noise(x, y, 0.3, s + 3), 61.0)),
        grain=plan.grain.sample(win.rows, win.cols))


# ---------------------------------------------------------------------------------------------
# Rendering one window.

def _render_window(plan, col0, row0, cols, rows):
    """The (3, rows, cols) uint8 image of one pixel window of the plan's grid."""
    win = _window(plan.grid, col0, row0, cols, rows, plan.pad)
    f = _fields(plan, win)
    img = _ground(plan, win, f)
    _paint(plan, win, f, img)
    _cracks(plan, win, img)
    _contact_shadows(plan, win, img)
    for car, front in plan.cars:
        _car(win, car, front, plan.grid.dx, img, plan.sun.vec)
    _people(plan, win, img)
    _cast_shadows(plan, win, f, img)
    _roofs(plan, win, f, img)
    _facades(plan, win, img)
    for crown in plan.crowns:
        _tree_crown(plan, win, crown, f, img)
    _poles(plan, win, img)
    _apply_exposure(plan.exposure, win, img)
    out = _sensor(plan, win, img)
    p = plan.pad
    if plan.look.jpeg_quality:
        return np.ascontiguousarray(_jpeg_tile(plan, out, col0, row0, cols, rows)
                                    .transpose(2, 0, 1))
    return np.ascontiguousarray(out[p:p + rows, p:p + cols].transpose(2, 0, 1))


JPEG_BLOCK = 8


def _jpeg_tile(plan, out, col0, row0, cols, rows):
    """The tile after a JPEG round trip of the 8-pixel blocks of the global grid it touches.

    The padded window holds those blocks whole (pad ≥ 8), so every tiling codes the same blocks.
    """
    p, b, grid = plan.pad, JPEG_BLOCK, plan.grid
    a0, r0 = col0 - col0 % b, row0 - row0 % b
    a1 = min(-(-(col0 + cols) // b) * b, grid.width)
    r1 = min(-(-(row0 + rows) // b) * b, grid.height)
    region = out[r0 - row0 + p:r1 - row0 + p, a0 - col0 + p:a1 - col0 + p]
    coded = _jpeg(region, plan.look.jpeg_quality)
    return coded[row0 - r0:row0 - r0 + rows, col0 - a0:col0 - a0 + cols]


def _jpeg(rgb, quality):
    """A JPEG round trip, as a drone's camera stores its images.

    No chroma subsampling: every 8 × 8 block is then coded on its own, so blocks cut on the
    global grid come out the same whichever tile codes them.
    """
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality),
                            cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444])
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]


def _ground(plan, win, f):
    """Asphalt, kerb, sidewalk tiles and tree pits, textured, as (H, W, 3) float32."""
    lay = plan.layout
    if lay.free_road is not None:
        road, kerb, grime = _free_masks(plan.free_rings, win)
        wear = np.ones(road.shape, np.float32)
    else:
        d_main, d_side = _kerb_distances(lay, win)
        d = np.minimum(d_main, d_side)  # signed distance to the kerb line, negative on the road
        road = d <= 0
        kerb = (d > 0) & (d <= KERB_W)
        grime = (d > -0.03) & road
        wear = _lane_wear(lay, win, d_main)
    mat = np.full(road.shape, PAVER, np.uint8)
    mat[road] = ASPHALT
    mat[kerb] = KERB
    mat[burn(win.grid, [(g, 1) for g in plan.pits]) > 0] = SOIL
    local = _paver_tone(plan, win)
    np.copyto(local, _asphalt_tone(plan, win, f, wear), where=road)
    if lay.free_road is not None:
        local[kerb] = 0.95
    else:
        r, c, tone = _kerb_tone(win, d_main, d_side, kerb)
        local[r, c] = tone
    local[grime] *= 0.62        # grime along the kerb's foot
    local *= _surface_tone(plan, f)
    rgb = np.take(plan.ground_rgb, mat, axis=0)
    rgb *= local[..., None]
    return rgb


def _surface_tone(plan, f):
    """Tone common to every ground material: stains at three scales and grain with specks."""
    grain_amp = 0.075 * min(1.0, math.sqrt(0.025 / plan.grid.dx))  # coarse cells average grain
    tone = f.macro * np.float32(0.16)
    tone += f.mid * np.float32(0.07)
    tone += f.meso * np.float32(0.06)
    tone += f.grain * np.float32(grain_amp)
    tone += np.float32(1 - 0.145)
    return tone


def _kerb_distances(lay, win):
    """Signed distances to the main road's kerb (column) and to the side roads' (row or
    full window, when a side road stops at the main road)."""
    h = lay.half_road
    d_main = (np.abs(win.ys - lay.road_y) - h).astype(np.float32)[:, None]
    d_side = np.full((1, win.xs.size), np.inf, np.float32)
    for k, cx in enumerate(lay.intersections):
        ds = (np.abs(win.xs - cx) - h).astype(np.float32)[None, :]
        if lay.arm_spans:
            lo, hi = lay.arm_spans[k]
            ds = np.where(((win.ys >= lo) & (win.ys <= hi))[:, None], ds, np.float32(np.inf))
        d_side = np.minimum(d_side, ds)
    return d_main, d_side


def _free_rings(layout):
    """A free layout's paved polygon, its kerb's outer edge and the kerb foot's inner edge."""
    road = layout.free_road
    if road is None:
        return None
    return road, road.buffer(KERB_W), road.buffer(-0.03)


def _free_masks(rings, win):
    """Road, kerb and kerb-foot masks of a free layout's paved polygon."""
    road_g, kerb_g, inner_g = rings
    road = burn(win.grid, [(road_g, 1)]) > 0
    kerb = (burn(win.grid, [(kerb_g, 1)]) > 0) & ~road
    inner = burn(win.grid, [(inner_g, 1)]) > 0
    return road, kerb, road & ~inner


def _lane_wear(lay, win, d_main):
    """Oil down the lanes and polished wheel paths, across the main road and the side roads."""
    return np.where(d_main <= 0, _lane_profile(win.ys - lay.road_y, lay)[:, None],
                    _side_lanes(lay, win.xs)[None, :]).astype(np.float32)


def _asphalt_tone(plan, win, f, wear):
    """Lane wear (oil down the lanes, polished wheel paths), repairs and their sealed edges."""
    lay = plan.layout
    wear = np.array(wear, np.float32)
    wear -= 1
    wear *= 0.3 + 1.4 * f.mid
    wear += 1
    patches = [(poly, i + 1) for i, (poly, _) in enumerate(lay.patches)
               if not poly.is_empty and _hits(win, poly)]
    if patches:
        ids = burn(win.grid, patches, np.uint16)
        factor = np.array([1.0] + [1 + 1.6 * t for _, t in lay.patches], np.float32)
        wear *= factor[ids]
        edges = burn(win.grid, [(plan.patch_edges[i - 1], 1) for _, i in patches])
        wear[edges > 0] *= 0.8
    return wear


def _lane_profile(offset, lay):
    """Tone across a road at `offset` metres from its centre line."""
    out = np.ones_like(offset)
    for k in range(2 * lay.lanes):
        t = offset - (k + 0.5 - lay.lanes) * lay.lane_w
        out -= 0.09 * _bump(t / 0.45)
        out += 0.035 * (_bump((t - 0.85) / 0.3) + _bump((t + 0.85) / 0.3))
    return out


def _side_lanes(layout, xs):
    nearest = np.full(xs.shape, 1e3)
    for cx in layout.intersections:
        nearest = np.where(np.abs(xs - cx) < np.abs(nearest), xs - cx, nearest)
    return _lane_profile(nearest, layout)


def _bump(t):
    return np.clip(1 - t * t, 0, None) ** 2


def _paver_tone(plan, win):
    """Square sidewalk tiles: one tone per tile, darker joints."""
    xs, ys = win.xs + TILE_SHIFT, win.ys + TILE_SHIFT
    ti, tj = np.floor(xs / TILE_M), np.floor(ys / TILE_M)
    ui = np.arange(ti.min(), ti.max() + 1)
    uj = np.arange(tj.min(), tj.max() + 1)
    # value noise at integer lattice points is one independent value per tile
    per_tile = value_noise(ui[None, :], uj[:, None], 1.0, plan.seed * 16 + 4)
    per_tile = np.where(per_tile > 0.96, 0.86, 0.95 + 0.1 * per_tile).astype(np.float32)
    tone = per_tile[(tj - uj[0]).astype(np.intp)[:, None], (ti - ui[0]).astype(np.intp)[None, :]]
    joint_w = max(0.008, 0.6 * plan.grid.dx)
    tone *= np.minimum(_joints(xs, TILE_M, joint_w, 0.3)[None, :],
                       _joints(ys, TILE_M, joint_w, 0.3)[:, None])
    return tone


def _joints(t, period, width, depth):
    """Tone factor of joints every `period` metres along t."""
    frac = t / period - np.floor(t / period)
    dist = np.minimum(frac, 1 - frac) * period
    return (1 - depth * np.clip(1 - dist / width, 0, 1)).astype(np.float32)


def _kerb_tone(win, d_main, d_side, kerb):
    """Kerb stones, 1 m long, with a shadowed back edge: tone at the kerb pixels."""
    r, c = np.nonzero(kerb)
    side = np.broadcast_to(d_side, kerb.shape)[r, c]
    nearer_main = d_main[r, 0] <= side
    tone = _joints(np.where(nearer_main, win.xs[c], win.ys[r]), 1.0, 0.012, 0.4)
    tone[np.minimum(d_main[r, 0], side) > KERB_W - 0.025] *= 0.75
    return r, c, tone


def _paint(plan, win, f, img):
    """Markings: paint colour blended over the ground by what is left of the paint."""
    cover, colour = paint_rasters(plan.layout, win.grid, plan.seed)
    r, c = np.nonzero(colour)
    dirt = 0.9 + 0.12 * f.meso[r, c] - 0.08 * f.macro[r, c] + 0.035 * f.grain[r, c]
    a = cover[r, c][:, None]
    img[r, c] = img[r, c] * (1 - a) + PAINT_RGB[colour[r, c]] * (dirt[:, None] * a)


def _cracks(plan, win, img):
    """Cracks run through asphalt and paint alike: a tar-darkened band around a dark core."""
    ids = burn(win.grid, [(g, 1) for g in plan.crack_bands]
                + [(g, 2) for g in plan.crack_cores])
    r, c = np.nonzero(ids)
    img[r, c] *= np.array([1.0, 0.9, 0.58], np.float32)[ids[r, c]][:, None]


def _contact_shadows(plan, win, img):
    """The dark ground right under and around a car (ambient occlusion)."""
    ao = _soft(plan, win, plan.car_contacts, SIGMAS["contact"])
    r, c = np.nonzero(ao)
    img[r, c] *= (1 - ao[r, c] * np.float32(0.55 / 255))[:, None]


def _car(win, car, front, cell, img, sun):
    """A car seen from above: body colour, glass, lights, mirrors and a sun highlight."""
    ext = 0.5 * math.hypot(car.length, car.width) + 0.3
    sl = _slices(win, (car.cx - ext, car.cy - ext, car.cx + ext, car.cy + ext))
    if sl is None:
        return
    dx, dy = win.xs[sl[1]][None, :] - car.cx, win.ys[sl[0]][:, None] - car.cy
    ch, sh = math.cos(car.heading), math.sin(car.heading)
    u, v = front * (dx * ch + dy * sh), -dx * sh + dy * ch
    half_l, half_w = car.length / 2, car.width / 2
    a, b = u / half_l, v / half_w      # a: -1 rear .. +1 front; b: -1 .. +1 across
    ab = np.abs(b)
    alpha = np.maximum(_rounded_box(u, v, half_l, half_w, 0.35, cell),
                       (np.abs(u - 0.3 * half_l) < 0.06) & (ab > 0.9) & (ab < 1.18))  # mirrors
    if not alpha.any():
        return
    sun_v = -sun[0] * sh + sun[1] * ch          # sun's side across the car
    shoulder = np.clip((ab - 0.84) / 0.16, 0, 1)
    tone = 1 - 0.4 * shoulder * np.where(b * sun_v > 0, 0.3, 1.0)
    tone = tone * (1 - 0.3 * np.clip((a - 0.8) / 0.2, 0, 1)
                   - 0.3 * np.clip((-0.85 - a) / 0.15, 0, 1))
    shine = (_bump(np.hypot((a + 0.15) / 0.45, (b - 0.3 * math.copysign(1, sun_v)) / 0.3))
             + 0.6 * _bump(np.hypot((a - 0.65) / 0.22, (b + 0.1) / 0.4)))
    rgb = np.asarray(car.color, np.float32) * tone[..., None] + (70 * shine)[..., None]
    glass = (((a > 0.12) & (a < 0.42) & (ab < 0.72 + 0.45 * (a - 0.12)))       # windscreen
             | ((a >= -0.52) & (a <= 0.12) & (ab > 0.7) & (ab < 0.86))       # side windows
             | ((a > -0.74) & (a < -0.52) & (ab < 0.7 - 0.3 * (-0.52 - a))))  # rear window
    rgb[glass] = GLASS_RGB + (35 * (1 - ab[glass]) + 60 * shine[glass] ** 2)[:, None]
    lamp = (ab > 0.5) & (ab < 0.85)
    rgb[lamp & (a > 0.95)] = (214, 214, 204)
    rgb[lamp & (a < -0.96)] = (150, 28, 28)
    view = img[sl]
    view += alpha[..., None].astype(np.float32) * (rgb - view)


def _rounded_box(u, v, half_l, half_w, radius, cell):
    """Coverage of a rounded rectangle, anti-aliased over one pixel."""
    qa, qb = np.abs(u) - (half_l - radius), np.abs(v) - (half_w - radius)
    sdf = (np.hypot(np.maximum(qa, 0), np.maximum(qb, 0)) + np.minimum(np.maximum(qa, qb), 0)
           - radius)
    return np.clip(0.5 - sdf / cell, 0, 1)


def _cast_shadows(plan, win, f, img):
    """One sun: buildings, trees (with sun flecks through the crown), cars and poles."""
    trees = _soft(plan, win, plan.tree_shadows, SIGMAS["tree"])
    flecks = np.clip(0.25 + 1.5 * f.meso, 0, 1)
    flecks *= trees
    hard = cv2.max(_soft(plan, win, plan.building_shadows, SIGMAS["building"]),
                   _soft(plan, win, plan.small_shadows, SIGMAS["small"]))
    _darken(img, cv2.max(flecks.astype(np.uint8), hard))


def _darken(img, shade):
    """Multiply img by the shadow tint where `shade` (0..255) says so."""
    img *= np.take(_SHADE_LUT, shade, axis=0)


_SHADE_LUT = 1 + np.arange(256, dtype=np.float32)[:, None] * ((SHADOW_TINT - 1) / 255)


def _roofs(plan, win, f, img):
    """Roofs: material colour, stains, corrugated sheets, clutter and the shadows on the roof."""
    lots = [lot for lot in plan.lots if _hits(win, lot.roof)]
    if not lots:
        return
    clutter = [item for lot in lots for item in lot.clutter]
    cids = burn(win.grid, [(g, i + 1) for i, (g, _) in enumerate(clutter)], np.uint16)
    table = np.array([(0, 0, 0)] + [rgb for _, rgb in clutter], np.float32)
    # shadows may fall from the clutter of a lot beyond the window onto a lot inside it
    shade = _soft(plan, win, [s for lot in plan.lots for s in lot.clutter_shadows],
                  SIGMAS["roof"])
    for lot in lots:
        sl = _slices(win, lot.roof.bounds)
        if sl is None:
            continue
        tone = 1 + 0.26 * (f.macro[sl] - 0.5) + 0.18 * (f.mid[sl] - 0.5)
        tone += 0.06 * (f.meso[sl] - 0.5) + 0.045 * f.grain[sl]
        tone *= _roof_grime(win, sl, lot.roof.bounds)
        ribs = _ribs(win.xs[sl[1]])[None, :] if lot.corrugated else np.float32(1)
        rgb = np.asarray(lot.color, np.float32) * (tone * ribs)[..., None]
        items = cids[sl] > 0
        rgb[items] = table[cids[sl][items]] * tone[items][:, None]
        _darken(rgb, shade[sl])
        img[sl] = rgb


def _roof_grime(win, sl, bounds):
    """Dirt gathers in the metre of roof next to the parapet, where rain water stands."""
    xa, ya, xb, yb = bounds
    xs, ys = win.xs[sl[1]], win.ys[sl[0]]
    edge = np.minimum(np.minimum(xs - xa, xb - xs)[None, :], np.minimum(ys - ya, yb - ys)[:, None])
    return (1 - 0.12 * np.clip(1.2 - edge, 0, 1)).astype(np.float32)


def _ribs(x):
    """Corrugated metal: ribs every 0.2 m across the façade, the sun-facing flank brighter."""
    frac = x / 0.2 - np.floor(x / 0.2)
    return (0.9 + 0.2 * np.where(frac < 0.6, frac / 0.6, (1 - frac) / 0.4)).astype(np.float32)


def _facades(plan, win, img):
    """The façade strip between a wall's foot and its leaned roof: storeys of windows."""
    for lot in plan.lots:
        sl = _slices(win, lot.facade.bounds)
        if sl is None:
            continue
        z = np.abs(win.ys[sl[0]] - lot.foot_y)[:, None] * (lot.height / lot.lean)  # height
        storey = z / 3.2 - np.floor(z / 3.2)
        bay = (win.xs[sl[1]] / 1.8 - np.floor(win.xs[sl[1]] / 1.8))[None, :]
        glass = ((storey > 0.3) & (storey < 0.8) & (bay > 0.15) & (bay < 0.85)) | (z < 3.0)
        lit = 0.95 if lot.sunny_facade else 0.55
        rgb = np.where(glass[..., None], GLASS_RGB * 1.4,
                       np.asarray(lot.wall_color, np.float32) * lit)
        img[sl] = rgb


def _tree_crown(plan, win, crown, f, img):
    """A crown: lumpy outline, leaf clumps lit on the sun's side, ragged edge."""
    reach = crown.radius * 1.4 + CROWN_FRINGE   # _crown_profile is at most 1.4
    sl = _slices(win, (crown.x - reach, crown.y - reach, crown.x + reach, crown.y + reach))
    if sl is None:
        return
    dx = win.xs[sl[1]][None, :] - crown.x
    dy = win.ys[sl[0]][:, None] - crown.y
    d = np.maximum(np.hypot(dx, dy), 1e-6)
    edge = crown.radius * _crown_profile(crown.harmonics, dx / d, dy / d)
    leaves = plan.leaves.sample(win.rows[sl[0]], win.cols[sl[1]])
    clump = f.meso[sl] + 0.12 * leaves
    # the fringe reaches at most 0.25 · 1.3 · 0.55 = 0.18 m < CROWN_FRINGE past the outline
    alpha = np.clip((edge - d) / 0.25 + 1.3 * (np.minimum(clump, 1.0) - 0.45), 0, 1)
    alpha = alpha.astype(np.float32)
    if not alpha.any():
        return
    q = np.minimum(d / edge, 1.0)
    sun = plan.sun.vec
    lam = np.clip(0.8 * (dx * sun[0] + dy * sun[1]) / edge + np.sqrt(1 - q * q) * sun[2], 0, 1)
    shade = (0.3 + 0.75 * lam) * np.clip(0.35 + 1.1 * clump, 0.2, None)
    shade *= 1 + 0.08 * f.grain[sl]
    rgb = crown.color * shade[..., None].astype(np.float32)
    rgb += ((lam * clump) ** 2 * 26)[..., None].astype(np.float32) * np.float32((1.0, 1.0, 0.2))
    view = img[sl]
    view += alpha[..., None] * (rgb - view)


def _people(plan, win, img):
    """Pedestrians from above: a head and shoulders, a blob of clothing colour."""
    if not plan.people:
        return
    ids = burn(win.grid, [(g, i + 1) for i, (g, _) in enumerate(plan.people)])
    r, c = np.nonzero(ids)
    table = np.array([(0, 0, 0)] + [rgb for _, rgb in plan.people], np.float32)
    img[r, c] = table[ids[r, c]]


def _poles(plan, win, img):
    ids = burn(win.grid, plan.pole_parts)
    r, c = np.nonzero(ids)
    img[r, c] = POLE_RGB[ids[r, c]]


def _apply_exposure(exp, win, img):
    """Per-image gain, stepping at the seams, times a drift across the scene."""
    image = (win.ys[:, None] > _clamped(exp.seam_y, win.cols)[None, :]).astype(np.uint8)
    image *= len(exp.seams_x) + 1
    for seam in exp.seams_x:
        image += win.xs[None, :] > _clamped(seam, win.rows)[:, None]
    img *= np.take(exp.gain, image, axis=0)
    # 1 + k·(u·p) is split into an x and a y factor; the product term is below 0.5 %
    ux, uy = exp.drift_dir
    img *= (1 + exp.drift * ((win.xs - exp.centre[0]) * ux)[:, None]).astype(np.float32)[None]
    img *= (1 + exp.drift * ((win.ys - exp.centre[1]) * uy)[:, None]).astype(np.float32)[:, None]


def _clamped(per_index, idx):
    """Values of a per-grid-row (or column) table at window indices, padding by the edge value."""
    return per_index[np.clip(idx, 0, per_index.size - 1)]


def _sensor(plan, win, img):
    """8-bit image with signal-dependent sensor noise, after a slight optical blur."""
    noise = plan.noise.sample(win.rows, win.cols)
    noise *= 1.6 + 0.02 * img[..., 1]          # shot noise grows with the signal
    chroma = plan.noise.sample(win.rows, win.cols, 7919)
    img[..., 0] += noise + chroma
    img[..., 1] += noise
    img[..., 2] += noise - 1.3 * chroma
    look = plan.look
    if look.gain != 1.0 or look.white_balance != (1.0, 1.0, 1.0):
        img *= np.float32(look.gain) * np.asarray(look.white_balance, np.float32)
    img8 = cv2.convertScaleAbs(img)              # values are >= 0: a saturating round to uint8
    sigma = look.blur_px
    r = int(math.ceil(3 * sigma))
    return cv2.GaussianBlur(img8, (2 * r + 1, 2 * r + 1), sigma)
