"""Colour of paint in an ortho: which hue a pixel has, and which pixels cannot be paint.

Paint is white, yellow or red. Sunlit leaves are bright against shade and as thin as paint,
but green; cars and roofs come in blues. Skylight alone lights a shadow, so everything in it
turns blue — paint included — while sun flecks through a crown (and sunlit bays between
shadows) stay the neutral grey of sunlit ground: they are warmer than the road around them,
and paint in the shade is not. "Around" is the road surface only (pixels the caller found no
brighter than their background) within half a metre, so neither the fleck itself nor sunlit
ground farther off dilutes the shade's tint. Sunlit paint beside a shadow is warm too, but a
fleck is at most as bright as sunlit road, and paint is brighter.

White cars are brighter than sunlit road too, and their rims and roof bars pass the top-hat
like paint, gluing a car to the arrow it stands on. No solid paint holds a square wider than
about 0.8 m (a 0.6 m bar, the widest arrow head), so what stays brighter than sunlit road
through a wider opening (the caller's BODY_WIDTH) is a body
(a car, a light roof or pavement), and its white pixels and those at its rim are no paint.
"""
import cv2
import numpy as np

FLOOR = 1.0
GREEN_EXCESS, BLUE_EXCESS = 0.1, 0.25   # share of brightness a hue may stand out by
CHROMA = 0.2             # share of brightness by which a paint hue stands out
WARMER = 0.12            # log blue/red below the surroundings' that marks a sun fleck
MIN_ROAD = 0.05         # share of road pixels in reach below which a tint is not judged
SUNLIT = 90              # percentile of the road's brightness taken as sunlit road
FLECK_MARGIN = 0.1       # log brightness over sunlit road that no fleck reaches
PERCENTILE_STEP = 7      # every 7th road pixel is plenty for that percentile
BODY_BRIGHTER = 0.22     # log brightness over sunlit road of a white body
YELLOW, RED = 2, 3


def paint_hue(planes):
    """Per-pixel paint colour code: 0 white or grey, YELLOW or RED (zeros for one band)."""
    hue = np.zeros(planes.shape[1:], np.uint8)
    if planes.shape[0] < 3:
        return hue
    r, g, b = planes[:3]
    v = np.maximum(np.maximum(r, g), np.maximum(b, FLOOR))
    hue[(r - np.maximum(g, b)) > CHROMA * v] = RED
    hue[(np.minimum(r, g) - b) > CHROMA * v] = YELLOW    # yellow is red enough, too
    return hue


def not_paint(planes, hue, reach, road, body=None):
    """Pixels of an ortho that cannot be paint: green or blue ones, sun flecks (grey pixels
    warmer than the `road` pixels within `reach` px and no brighter than sunlit road), and,
    given `body` = (width, rim) in px, white bodies wider than `width` with `rim` px around
    them. All False for a single band."""
    if planes.shape[0] < 3:
        return np.zeros(planes.shape[1:], bool)
    r, g, b = planes[:3]
    v = np.maximum(np.maximum(r, g), np.maximum(b, FLOOR))
    # shade tints white paint a little blue, hence the looser blue limit
    coloured = ((g - np.maximum(r, b)) >= GREEN_EXCESS * v) | \
        ((b - np.maximum(r, g)) >= BLUE_EXCESS * v)
    tint = np.log((b + 1.0) / (r + 1.0)).astype(np.float32)
    size = (2 * reach + 1, 2 * reach + 1)
    weight = cv2.blur(road.astype(np.float32), size)
    around = cv2.blur(np.where(road, tint, np.float32(0)), size) / np.maximum(weight, 1e-6)
    around[weight < MIN_ROAD] = tint[weight < MIN_ROAD]    # no road in reach: no judgement
    fleck = (around - tint > WARMER) & (hue == 0)
    if not road.any():
        return coloured | fleck
    sunlit = np.percentile(v[road][::PERCENTILE_STEP], SUNLIT)
    fleck &= v <= sunlit * np.exp(FLECK_MARGIN)
    if body is None:
        return coloured | fleck
    return coloured | fleck | (_bodies(v, sunlit, *body) & (hue == 0))


def _bodies(v, sunlit, width, rim):
    """Pixels of bodies wider than `width` px brighter than sunlit road, and `rim` px around."""
    square = np.ones((width, width), np.uint8)
    wide = cv2.morphologyEx(v.astype(np.float32), cv2.MORPH_OPEN, square)
    bright = (wide > sunlit * np.exp(BODY_BRIGHTER)).astype(np.uint8)
    return cv2.dilate(bright, np.ones((2 * rim + 1,) * 2, np.uint8)) > 0
