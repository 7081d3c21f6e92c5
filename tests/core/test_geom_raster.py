"""core.geom_raster.burn: a pixel is burnt when its centre lies inside the polygon."""
import numpy as np
from shapely.geometry import Point, box

from semantic_registration.core.geom_raster import burn
from semantic_registration.core.raster_io import Grid


def _grid(cell=1.0, size=50):
    return Grid(1000.0, 2000.0, cell, cell, size, size, "")


def test_a_box_on_pixel_edges_burns_exactly_its_pixels():
    grid = _grid()
    out = burn(grid, [(box(1005, 1960, 1015, 1980), 7)])   # 10 × 20 m
    assert (out == 7).sum() == 200
    assert (out[20:40, 5:15] == 7).all()     # rows 20..39, cols 5..14


def test_pixel_centres_on_a_shifted_box_and_a_ring():
    grid = _grid()
    # edges 0.3 px off the pixel edges: still 10 × 20 centres inside
    assert burn(grid, [(box(1005.3, 1960.3, 1015.3, 1980.3), 1)]).sum() == 200
    # a 0.4 m wide box between two rows of centres burns nothing
    assert burn(grid, [(box(1005.0, 1960.55, 1015.0, 1960.95), 1)]).sum() == 0
    ring = Point(1025, 1975).buffer(10).difference(Point(1025, 1975).buffer(5))
    out = burn(grid, [(ring, 1)]).astype(bool)
    rows, cols = np.nonzero(np.ones((50, 50), bool))
    r = np.hypot(cols + 0.5 - 25, rows + 0.5 - 25).reshape(50, 50)
    clear = (r < 4.9) | ((r > 5.1) & (r < 9.9)) | (r > 10.1)   # centres off the circles
    assert (out[clear] == ((r > 5) & (r < 10))[clear]).all()


def test_windows_of_a_grid_join_without_seams():
    grid = _grid(cell=0.37, size=97)
    shapes = [(Point(1017.3, 1982.1).buffer(6.1), 1),
              (box(1003.05, 1970.2, 1030.0, 1971.3).buffer(0.4), 2)]
    whole = burn(grid, shapes)
    tiled = np.zeros_like(whole)
    for c0 in range(0, 97, 23):
        for r0 in range(0, 97, 31):
            w, h = min(23, 97 - c0), min(31, 97 - r0)
            tiled[r0:r0 + h, c0:c0 + w] = burn(grid.window(c0, r0, w, h), shapes)
    assert whole.any() and (tiled == whole).all()
