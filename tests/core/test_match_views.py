"""Geometry of matching: common grid, windows and their cores, views (warp and keypoint
mapping agree) and the consistency gate."""
import numpy as np
import pytest

from semantic_registration.core.errors import InputError, OverlapError
from semantic_registration.core.match.gate import consistent
from semantic_registration.core.match.pairing import Pairs
from semantic_registration.core.match.views import (View, common_grid, plan_windows,
                                                    rotation_about)
from semantic_registration.core.raster_io import Grid
from semantic_registration.core.transform import Affine


def test_common_grid_covers_the_overlap_on_the_reference_pixels():
    ref = Grid(1000.0, 2000.0, 0.02, 0.02, 3000, 2000)
    tgt = Grid(1010.013, 1990.0, 0.05, 0.05, 1000, 1000)
    grid = common_grid(ref, tgt, 0.02)
    x0, y0, x1, y1 = grid.bounds
    assert x0 <= 1010.013 < x0 + 0.02 and y1 == pytest.approx(1990.0)
    assert x1 >= 1060.0 - 1e-9 and y0 <= 1960.0 + 1e-9
    assert ((x0 - 1000.0) / 0.02) == pytest.approx(round((x0 - 1000.0) / 0.02))
    with pytest.raises(OverlapError, match="do not overlap"):
        common_grid(ref, Grid(5000.0, 2000.0, 0.05, 0.05, 10, 10), 0.05)


def test_windows_keep_full_size_and_their_cores_share_out_every_point():
    grid = Grid(0.0, 100.0, 0.1, 0.1, 2500, 700)
    windows = plan_windows(grid, 1024, 128)
    assert {(w.grid.width, w.grid.height) for w in windows} == {(1024, 700)}
    assert len(windows) == 3
    starts = sorted(w.grid.x0 for w in windows)
    assert starts[0] == 0.0 and starts[-1] + 102.4 == pytest.approx(250.0)
    pts = np.random.default_rng(0).uniform([0, 30], [250, 100], (2000, 2))
    owners = np.sum([w.owns(pts) for w in windows], axis=0)
    assert (owners == 1).all()
    with pytest.raises(InputError, match="overlap"):
        plan_windows(grid, 256, 200)


def test_warp_and_keypoint_mapping_agree_under_rotation():
    box = Grid(0.0, 100.0, 0.1, 0.1, 1000, 1000)
    image = np.zeros((1000, 1000), np.float32)
    image[600, 400] = 1.0                      # its centre: x = 40.05, y = 39.95
    window = box.window(250, 250, 500, 500)    # 25..75 m
    view = View(window, rotation_about((50.0, 50.0), 30.0))
    warped = view.warp(image, box)
    rows, cols = np.indices(warped.shape)
    assert warped.sum() > 0.9
    col, row = (cols * warped).sum() / warped.sum(), (rows * warped).sum() / warped.sum()
    x, y = view.to_map(col, row)
    assert np.hypot(x - 40.05, y - 39.95) < 0.02
    # and the view shows that point rotated 30° counter-clockwise about the centre
    seen = Affine.similarity(1.0, 30.0, about=(50.0, 50.0)).apply(40.05, 39.95)
    assert np.hypot(*np.subtract(window.to_map(col + 0.5, row + 0.5), seen)) < 0.02


def test_consistency_gate_drops_matches_off_by_one_stripe():
    rng = np.random.default_rng(1)
    src = rng.uniform(0, 20, (100, 2))
    shift = Affine(e=0.8, f=-0.3)
    dst = np.column_stack(shift.apply(*src.T)) + rng.normal(0, 0.01, (100, 2))
    dst[80:] += [0.9, 0.0]                     # the next stripe of a crossing
    pairs = Pairs(src, dst, np.ones(100), np.ones(100, int), np.ones(100, int))
    keep = consistent(pairs, Affine(e=0.75, f=-0.25), 0.3, 0.5)
    assert keep[:80].all() and not keep[80:].any()


def test_consistency_gate_votes_only_near_the_alignment():
    """A window whose matches mostly sit a stripe off cannot move the vote there."""
    rng = np.random.default_rng(2)
    src = rng.uniform(0, 20, (100, 2))
    dst = src + rng.normal(0, 0.01, (100, 2))
    dst[30:] += [0.9, 0.0]                     # most matches one stripe off
    pairs = Pairs(src, dst, np.ones(100), np.ones(100, int), np.ones(100, int))
    keep = consistent(pairs, Affine(), 0.08, 0.3)
    assert keep[:30].all() and not keep[30:].any()
    # without the radius the stripe would have won the vote
    assert not consistent(pairs, Affine(), 0.08, 10.0)[:30].any()
