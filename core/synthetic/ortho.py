"""UAV RGB orthophoto of a SceneLayout: what a 2 cm drone mosaic of the street looks like.

Draw order, bottom to top: ground (asphalt with lane wear, repairs and cracks; kerb; sidewalk
tiles; tree pits), paint, contact shadows under cars, cars, cast shadows of one sun (buildings,
trees, cars, poles), roofs with their clutter and the strip of façade their lean uncovers, tree
crowns, pole tops; then exposure (a smooth drift over the scene and per-image gains that step at
mosaic seams), sensor noise and a slight optical blur. The layout's style (style.OrthoStyle)
moves the sun, sets the blur, exposure and white balance, and may pass the image through JPEG;
a concrete road is lighter than asphalt.

The scene plan (ortho_plan.py) holds what does not depend on the tile; this module renders
it window by window. Tiles join without seams whatever the tile size: each tile is drawn on a
window padded by the widest blur, blurs run on 8-bit images (OpenCV's fixed-point Gaussian
gives a pixel the same value wherever the window lies), per-pixel maths is plain arithmetic (no
vectorised sin or atan, whose last bit may depend on an array's layout), and everything random
is a function of map coordinates (`noise.py`, evaluated on lattice nodes fixed to the global
pixel grid) or, for pixel-scale grain and sensor noise, of the global pixel index.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np
from shapely.ops import unary_union

from ..errors import InputError
from ..geom_raster import burn
from ..progress import NO_PROGRESS
from ..raster_io import Grid, RasterWriter
from .noise import fractal_noise, value_noise
from .ortho_plan import (ASPHALT, CROWN_FRINGE, GLASS_RGB, JPEG_BLOCK, KERB, KERB_W, PAINT_RGB,
                         PAVER, POLE_RGB, SHADOW_TINT, SIGMAS, SOIL, TILE_M, TILE_MIN, TILE_SHIFT,
                         _crown_profile, _plan)
from .paint import paint_rasters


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
