"""Paint extraction: thin strokes brighter than the road around them.

Shading is multiplicative — sun and shadow in the ortho, range falloff and incidence in LiDAR
intensity — so the work is done on log brightness, where it becomes an additive offset that a
morphological white top-hat removes: contrast = log b − opening(log b), with the opening's
square a few times wider than the widest stroke, so paint does not fit in it and the local
road level survives. The contrast is then a log ratio to the local background, the same in
sun and in shade. Brightness is max(R, G, B) in an ortho, so red and yellow paint count as
much as white (their luminance is close to asphalt's). Nodata pixels are left out of the
opening instead of being filled. Paint is where the contrast passes a hysteresis threshold
(seeds above HIGH, grown through LOW), outside pixels whose colour rules paint out. In an
ortho the levels follow the ground's texture (texture()): worn paint on fine asphalt stands
out less than fresh paint but still clear of the grain, down to FAINT_HIGH and FAINT_LOW.
"""
import warnings

import cv2
import numpy as np

WIDEST_STROKE = 0.5      # m: the widest stroke of any marking (stop lines, crossing stripes)
SE_FACTOR = 2.5          # structuring square = this × the widest stroke
MIN_SE_PX = 5
HIGH, LOW = 0.45, 0.22   # hysteresis on the log contrast: ratios 1.57 (seeds), 1.25 (extent)
FINE_CELL = 0.05         # m: at coarser cells paint blends into its neighbours' pixels
SIGNAL_BLUR, BACKGROUND_BLUR = 0.02, 0.04  # m: Gaussian sigmas against sensor noise
MIN_BLUR = 0.3           # px: a narrower blur is skipped (coarse rasters are smooth already)
FLOOR = 1.0              # brightness floor before the log (dark pixels, zero intensity)
CUT_CELL = 0.04          # m: from this cell up, partly covered pixels are cut (finer, they
                         # fatten a stroke by 2 cm at most, and the cut's ragged rim breaks
                         # worn lines into dash-like pieces: demo registration 0.3 → 0.7 cm)
PEAK_REACH = 0.1         # m: a paint pixel's own stroke peaks this close to it (or 2 px)
PEAK_BLUR = 0.7          # px: sigma of that blur
EDGE_KEEP = 0.04         # m (at least a pixel) inside the mask that keeps its place
TEXTURE_BLOCK = 1.0      # m: blocks whose median contrast measures the ground's texture
TEXTURE_REACH = 1        # blocks: the least median this many blocks around (paint raises a
                         # block's median; a paint-free block lies this close to most pixels)
TEXTURE_CELL = 0.1       # m: at coarser cells the grain is averaged away (and a block is a
                         # few stripes): the levels stay HIGH and LOW
SEED_BLUR = 0.04         # m: Gaussian sigma of the contrast that seeds must pass there
SEED_TEXTURE, GROW_TEXTURE = 4.5, 3.2   # hysteresis levels in units of the texture, where
                         # they fall below HIGH and LOW (fine asphalt shows worn paint)…
FAINT_HIGH, FAINT_LOW = 0.33, 0.17   # … but no lower: below, roof parapets and the grain's
                         # blobs pass (bench_segment, randomized: background false positives
                         # 5 % → 21 % without them)


def brightness(planes):
    """Per-pixel brightness: max over the bands (a single band as is)."""
    return planes.max(axis=0) if planes.shape[0] > 1 else planes[0]


def undo_max_filter(planes, valid, size):
    """Grey erosion by the `size` px square of a raster that went through a maximum filter of
    that size: together they make a closing, so every bright mark has its own width again
    (the filter fattened it by size // 2 cells a side: a whole line width at 10 cm cells),
    while the gaps the filter closed stay closed. Nodata neither erodes nor is eroded."""
    if size <= 1:
        return planes
    kernel = np.ones((size, size), np.uint8)
    out = np.empty_like(planes)
    for k, plane in enumerate(planes):
        eroded = cv2.erode(np.where(valid, plane, np.float32(np.inf)), kernel,
                           borderType=cv2.BORDER_REPLICATE)
        out[k] = np.where(valid, eroded, plane)
    return out


def se_pixels(cell):
    """Edge of the background square in pixels for a cell size in metres (odd)."""
    n = max(MIN_SE_PX, int(round(SE_FACTOR * WIDEST_STROKE / cell)))
    return n | 1


def log_contrast(bright, valid, se, cell, open_edges=False):
    """log(b / local background): white top-hat of log brightness, nodata ignored.

    Pixel noise is smoothed first (more for the background, whose erosion would otherwise
    follow the darkest grains of the asphalt). `open_edges`: beyond the raster's edge is
    nodata too, so a strip along the edge narrower than the square (an ortho's roof behind
    its parapet's groove) is its own background, not a bright band.
    """
    logb = np.log(np.maximum(bright, FLOOR)).astype(np.float32)
    fill = np.float32(np.median(logb[valid])) if valid.any() else np.float32(0)
    logb = np.where(valid, logb, fill)    # keeps the blurs from smearing nodata values in
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (se, se))
    smooth = _blur(logb, BACKGROUND_BLUR / cell)
    logb = _blur(logb, SIGNAL_BLUR / cell)
    r = se // 2 if open_edges else 0
    padded = np.pad(np.where(valid, smooth, np.float32(np.inf)), r, constant_values=np.inf)
    eroded = cv2.erode(padded, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=np.inf)
    eroded[~np.isfinite(eroded)] = -np.inf      # no valid pixel in reach: no background
    background = cv2.dilate(eroded, kernel, borderType=cv2.BORDER_CONSTANT,
                            borderValue=-np.inf)[r:r + bright.shape[0], r:r + bright.shape[1]]
    out = logb - background
    out[~valid | ~np.isfinite(out)] = 0.0
    return out


def _blur(image, sigma):
    return cv2.GaussianBlur(image, (0, 0), sigma) if sigma >= MIN_BLUR else image


def contrast_scale(cell):
    """Factor on contrast thresholds for a cell size: strokes only a few pixels wide lose
    contrast to the pixels around them, while averaging over big cells lowers the noise."""
    return float(np.clip((FINE_CELL / cell) ** 0.5, 0.5, 1.0))


def hysteresis(contrast, high, low, seeds=None):
    """Pixels above `low` connected to a pixel above `high` (in `seeds`, if given: a
    smoothed contrast, which the grain's specks do not reach)."""
    weak = (contrast > low).astype(np.uint8)
    n, labels = cv2.connectedComponents(weak, connectivity=8)
    keep = np.zeros(n, bool)
    keep[np.unique(labels[(contrast if seeds is None else seeds) > high])] = True
    keep[0] = False
    return keep[labels]


def paint_mask(planes, valid, cell, exclude, open_edges=False, relative=False):
    """(paint mask bool, log contrast float32, bare road bool, texture float32) of a window.
    `exclude(road)` gives the pixels that are no paint from the road surface (valid pixels
    no brighter than their background by the low level); bare road is the road surface that
    is not excluded: ground seen to hold no paint. `relative`: the hysteresis levels follow
    the local texture of the ground where it is finer than fresh paint needs (worn paint,
    bright asphalt); otherwise texture is None."""
    contrast = log_contrast(brightness(planes), valid, se_pixels(cell), cell, open_edges)
    k = contrast_scale(cell)
    high, low, tex = HIGH * k, LOW * k, None
    if relative and cell <= TEXTURE_CELL:
        tex = texture(contrast, valid, cell)
        high = np.clip(SEED_TEXTURE * tex, FAINT_HIGH * k, high)
        low = np.clip(GROW_TEXTURE * tex, FAINT_LOW * k, low)
    road = valid & (contrast <= low)
    excluded = exclude(road)
    contrast[excluded] = 0.0
    mask = hysteresis(contrast, high, low,
                      None if tex is None else _blur(contrast, SEED_BLUR / cell))
    if cell >= CUT_CELL:
        mask = half_contrast(mask, contrast, cell)
    return mask, contrast, road & ~excluded, tex


def texture(contrast, valid, cell):
    """Per pixel, the ground's texture: the least median contrast of the TEXTURE_BLOCK
    blocks within TEXTURE_REACH blocks (paint-free ones), smoothly interpolated.

    The top-hat of bare asphalt is its grain, and its median grows with the grain's
    amplitude: a level in units of it holds paint as faint as the grain allows, on fine
    asphalt as on coarse."""
    n = max(4, int(round(TEXTURE_BLOCK / cell)))
    rows, cols = contrast.shape
    br, bc = -(-rows // n), -(-cols // n)
    blocks = np.full((br * n, bc * n), np.nan, np.float32)
    blocks[:rows, :cols] = np.where(valid, contrast, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # blocks without data: nan
        med = np.nanmedian(blocks.reshape(br, n, bc, n).transpose(0, 2, 1, 3)
                           .reshape(br, bc, n * n), axis=2)
    med = np.where(np.isfinite(med), med, np.float32(np.inf)).astype(np.float32)
    size = 2 * TEXTURE_REACH + 1
    least = cv2.erode(med, np.ones((size, size), np.uint8), borderType=cv2.BORDER_REPLICATE)
    least[~np.isfinite(least)] = np.float32(HIGH)
    full = cv2.resize(least, (bc * n, br * n), interpolation=cv2.INTER_LINEAR)
    return full[:rows, :cols]
def half_contrast(mask, contrast, cell, level=0.4):
    """The mask cut back to where the brightness is `level` of the way from the background to
    the stroke's own peak nearby.

    The hysteresis keeps every pixel that paint covers in part, so it fattens each stroke by
    up to a pixel a side: 2 cm at 2 cm cells, but a whole line width at 10 cm, where lines
    grow into bars and touching markings merge. A pixel at least half covered is paint,
    whatever the cell; pixels well inside keep their place (worn patches stay filled). The
    peak is taken on a slightly blurred contrast, so one noisy pixel does not cut a faint
    stroke away.
    """
    r = max(2, int(round(PEAK_REACH / cell)))
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2)
    steady = cv2.GaussianBlur(np.where(mask, contrast, np.float32(0)), (0, 0), PEAK_BLUR)
    peak = cv2.dilate(steady, disk)
    edge = np.log1p(level * np.expm1(peak))
    band = max(1, int(round(EDGE_KEEP / cell)))
    inner = cv2.erode(mask.astype(np.uint8), np.ones((2 * band + 1,) * 2, np.uint8)) > 0
    return inner | (mask & (contrast >= edge))
