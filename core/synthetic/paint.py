"""Where the paint is and how much of it is left: shared by the ortho and the LiDAR simulator.

Paint coverage in [0, 1] at any map point: 1 on fresh paint, less where worn (wear varies per
marking and along it, so worn paint has holes), times the marking's contrast, 0 off paint.
Colour index: 0 none, 1 white, 2 yellow, 3 red. Unclassed paint (layout.other_paint) is paint
like any other here; pieces a marking has lost (Marking.missing) carry none.
"""
import numpy as np

from ..geom_raster import burn
from .noise import fractal_noise

COLORS = {"white": 1, "yellow": 2, "red": 3}


def paint_rasters(layout, grid, seed=0):
    """(coverage float32, colour uint8) on `grid`."""
    paint = layout.paint
    colour = burn(grid, [(m.painted, COLORS[m.color]) for m in paint])
    wear = burn(grid, [(m.painted, int(round(m.wear * 250))) for m in paint])
    rows, cols = np.nonzero(colour)  # noise only where there is paint
    x, y = grid.to_map(cols + 0.5, rows + 0.5)
    cover = np.zeros(colour.shape, np.float32)
    cover[rows, cols] = coverage(wear[rows, cols] / 250.0, x, y, seed)
    if any(m.contrast != 1.0 for m in paint):
        contrast = burn(grid, [(m.painted, int(round(m.contrast * 250))) for m in paint])
        cover[rows, cols] *= contrast[rows, cols] / np.float32(250.0)
    return cover, colour


def coverage(wear, x, y, seed=0):
    """Paint left at (x, y) for a marking of `wear`: worn paint thins out in patches."""
    grain = fractal_noise(x, y, 0.4, seed + 7, octaves=3)
    return np.clip(1.0 - wear * (0.4 + 1.6 * grain), 0.0, 1.0).astype(np.float32)
