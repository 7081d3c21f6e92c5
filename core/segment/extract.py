"""Paint extraction: thin strokes brighter than the road around them.

Shading is multiplicative — sun and shadow in the ortho, range falloff and incidence in LiDAR
intensity — so the work is done on log brightness, where it becomes an additive offset that a
morphological white top-hat removes: contrast = log b − opening(log b), with the opening's
square a few times wider than the widest stroke, so paint does not fit in it and the local
road level survives. The contrast is then a log ratio to the local background, the same in
sun and in shade. Brightness is max(R, G, B) in an ortho, so red and yellow paint count as
much as white (their luminance is close to asphalt's). Nodata pixels are left out of the
opening instead of being filled.
"""
import cv2
import numpy as np

WIDEST_STROKE = 0.5      # m: the widest stroke of any marking (stop lines, crossing stripes)
SE_FACTOR = 2.5          # structuring square = this × the widest stroke
MIN_SE_PX = 5
HIGH, LOW = 0.45, 0.22   # hysteresis on the log contrast: ratios 1.57 (seeds) and 1.25 (extent)
SIGNAL_BLUR, BACKGROUND_BLUR = 1.0, 2.0   # px: Gaussian sigmas against sensor noise
GREEN_EXCESS, BLUE_EXCESS = 0.1, 0.25   # share of brightness a hue may stand out by
FLOOR = 1.0              # brightness floor before the log (dark pixels, zero intensity)


def brightness(planes):
    """Per-pixel brightness: max over the bands (a single band as is)."""
    return planes.max(axis=0) if planes.shape[0] > 1 else planes[0]


def se_pixels(cell):
    """Edge of the background square in pixels for a cell size in metres (odd)."""
    n = max(MIN_SE_PX, int(round(SE_FACTOR * WIDEST_STROKE / cell)))
    return n | 1


def log_contrast(bright, valid, se):
    """log(b / local background): white top-hat of log brightness, nodata ignored.

    Pixel noise is smoothed first (more for the background, whose erosion would otherwise
    follow the darkest grains of the asphalt).
    """
    logb = np.log(np.maximum(bright, FLOOR)).astype(np.float32)
    fill = np.float32(np.median(logb[valid])) if valid.any() else np.float32(0)
    logb = np.where(valid, logb, fill)    # keeps the blurs from smearing nodata values in
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (se, se))
    smooth = cv2.GaussianBlur(logb, (0, 0), BACKGROUND_BLUR)
    logb = cv2.GaussianBlur(logb, (0, 0), SIGNAL_BLUR)
    eroded = cv2.erode(np.where(valid, smooth, np.float32(np.inf)), kernel,
                       borderType=cv2.BORDER_REPLICATE)
    eroded[~np.isfinite(eroded)] = -np.inf      # no valid pixel in reach: no background
    background = cv2.dilate(eroded, kernel, borderType=cv2.BORDER_REPLICATE)
    out = logb - background
    out[~valid | ~np.isfinite(out)] = 0.0
    return out


def hysteresis(contrast, high=HIGH, low=LOW):
    """Pixels above `low` connected to a pixel above `high`."""
    weak = (contrast > low).astype(np.uint8)
    n, labels = cv2.connectedComponents(weak, connectivity=8)
    keep = np.zeros(n, bool)
    keep[np.unique(labels[contrast > high])] = True
    keep[0] = False
    return keep[labels]


def paint_colour(planes):
    """Pixels whose colour paint can have: white or grey, yellow, red (not green or blue).

    Sunlit leaves are bright against shade and as thin as paint; their hue gives them away.
    Shade tints white paint a little blue, hence the looser blue limit.
    """
    r, g, b = planes[:3]
    v = np.maximum(np.maximum(r, g), np.maximum(b, FLOOR))
    return ((g - np.maximum(r, b)) < GREEN_EXCESS * v) & ((b - np.maximum(r, g)) < BLUE_EXCESS * v)


def paint_mask(planes, valid, cell):
    """(paint mask bool, log contrast float32) of a window."""
    contrast = log_contrast(brightness(planes), valid, se_pixels(cell))
    if planes.shape[0] >= 3:
        contrast[~paint_colour(planes)] = 0.0
    return hysteresis(contrast), contrast
