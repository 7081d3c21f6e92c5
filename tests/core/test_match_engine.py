"""Stage 3 end to end on small synthetic scenes with known truth (truth semantic rasters, so
matching is tested on its own)."""
import numpy as np
import pytest
from osgeo import gdal

from semantic_registration.core.errors import Cancelled, CrsError, InputError, OverlapError
from semantic_registration.core.match import match_features
from semantic_registration.core.progress import Progress
from semantic_registration.core.raster_io import RasterWriter, raster_grid
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.tests.core.match_scenes import errors, make_pair


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return make_pair(str(tmp_path_factory.mktemp("pair")), SceneParams.test(seed=3))


def _match(p, **kw):
    return match_features(p["ortho"], p["intensity"], reference_semantic=p["ortho_semantic"],
                          target_semantic=p["intensity_semantic"], **kw)


def _class_at(path, xy):
    ds = gdal.Open(path)
    col, row = raster_grid(ds).to_pixel(xy[:, 0], xy[:, 1])
    return ds.ReadAsArray()[row.astype(int), col.astype(int)]


@pytest.mark.slow
def test_default_matches_semantic_images_correctly_with_classes(pair):
    m, s = _match(pair)
    err = errors(m, pair["truth_affine"])
    assert len(m) >= 400 and (err <= 0.1).mean() >= 0.8
    assert set(m.method) == {"xfeat_lighterglue"} and s["match_on"] == "semantic"
    assert s["aligned"] and abs(s["rotation_deg"] - pair["truth_affine"].decompose()[
        "rotation_deg"]) < 0.3
    # classes come from the semantic raster at each end (the nearest marked cell: keypoints
    # sit on edges), and agree on correct matches
    on_ref, on_tgt = (_class_at(pair["ortho_semantic"], m.dst),
                      _class_at(pair["intensity_semantic"], m.src))
    assert (m.dst_class[on_ref > 0] == on_ref[on_ref > 0]).all()
    assert (m.src_class[on_tgt > 0] == on_tgt[on_tgt > 0]).all()
    ok = err <= 0.1
    assert (m.dst_class > 0).mean() > 0.95 and (m.src_class[ok] == m.dst_class[ok]).mean() > 0.95
    assert np.hypot(*(m.dst - m.src).T).max() <= 3.0


@pytest.mark.parametrize("method", ["sift_flann", "rootsift_flann"])
def test_sift_baselines_match_semantic_images(pair, method):
    m, s = _match(pair, method=method, max_rotation=45)
    err = errors(m, pair["truth_affine"])
    assert len(m) >= 20 and (err <= 0.1).mean() >= 0.8
    assert s["aligned"] and s["overlap_search"]["best"]["score"] > 0.5


@pytest.mark.slow
def test_original_rasters_match_and_still_carry_classes(pair):
    m, s = _match(pair, match_on="original")
    err = errors(m, pair["truth_affine"])
    assert s["match_on"] == "original" and (err <= 0.1).sum() >= 50
    on_ref = _class_at(pair["ortho_semantic"], m.dst)
    assert (m.dst_class[on_ref > 0] == on_ref[on_ref > 0]).all()


def test_resolution_difference_vanishes_on_the_common_cell(tmp_path):
    p = make_pair(str(tmp_path), SceneParams.test(seed=5), target_cell=0.064)
    m, s = _match(p, max_rotation=0)
    assert s["cell_size"] == pytest.approx(0.064)
    # keypoints are whole cells: two cells of error is still a correct match
    assert (errors(m, p["truth_affine"]) <= 0.128).mean() >= 0.8 and len(m) >= 200


@pytest.mark.slow
def test_rotation_search_finds_25_degrees(tmp_path):
    p = make_pair(str(tmp_path), SceneParams.test(seed=3, rotation_deg=25.0, shift=(0.6, -0.4),
                                                  scale=1.0))
    m, s = _match(p, window=512)         # the default prior: 3 m at the centre, ±30°
    assert s["rotation_deg"] == pytest.approx(-25.0, abs=0.1)
    err = errors(m, p["truth_affine"])
    assert (err <= 0.1).mean() >= 0.7 and len(m) >= 300


def test_windows_without_markings_are_skipped(pair, tmp_path):
    ds = gdal.Open(pair["ortho_semantic"])
    grid = raster_grid(ds)
    classes = ds.ReadAsArray()
    classes[:, grid.width // 2:] = 0             # no markings in the east half
    west = str(tmp_path / "west.tif")
    with RasterWriter(west, grid) as w:
        w.write(classes)
    m, s = match_features(pair["ortho"], pair["intensity"], reference_semantic=west,
                          target_semantic=pair["intensity_semantic"], window=256, overlap=32,
                          max_rotation=0)
    full = _match(pair, window=256, overlap=32, max_rotation=0)[1]
    assert s["windows"] == full["windows"]
    assert s["windows_skipped"] >= full["windows_skipped"] + 3
    x_mid = grid.x0 + grid.width // 2 * grid.dx
    assert len(m) >= 100 and (m.dst[:, 0] < x_mid + 0.2).all()


def test_cancel_stops_matching(pair):
    calls = []

    def cancelled():
        calls.append(1)
        return len(calls) > 2

    with pytest.raises(Cancelled):
        _match(pair, progress=Progress(is_cancelled=cancelled))


def test_bad_inputs_raise_clear_errors(pair, tmp_path):
    with pytest.raises(InputError, match="semantic rasters"):
        match_features(pair["ortho"], pair["intensity"])
    with pytest.raises(InputError, match="unknown matching method"):
        _match(pair, method="orb")
    other_crs = str(tmp_path / "crs.tif")
    gdal.Translate(other_crs, pair["intensity"], outputSRS="EPSG:3857")
    with pytest.raises(CrsError, match="not in the CRS"):
        match_features(pair["ortho"], other_crs, match_on="original")
    far = str(tmp_path / "far.tif")
    gt = list(gdal.Open(pair["intensity"]).GetGeoTransform())
    gdal.Translate(far, pair["intensity"], outputBounds=[gt[0] + 1e4, gt[3], gt[0] + 1e4 + 40,
                                                         gt[3] - 63.12])
    with pytest.raises(OverlapError, match="do not overlap"):
        match_features(pair["ortho"], far, match_on="original")
