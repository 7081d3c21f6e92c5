import laspy
import numpy as np
import pytest
from osgeo import gdal
from shapely import wkb
from shapely.geometry import Point

from semantic_registration.core.apply import (apply_to_las, apply_to_raster, apply_to_vector,
                                              pdal_matrix)
from semantic_registration.core.errors import InputError, RefusedError
from semantic_registration.core.filter import filter_matches, require_matches
from semantic_registration.core.matches import Matches, read_matches, write_matches
from semantic_registration.core.raster_io import crs_wkt
from semantic_registration.core.transform import Affine
from semantic_registration.core.vector_io import read_layer, write_layer

TRUE = Affine.similarity(1.002, 1.5, 0.6, -0.4, about=(250040.0, 2650030.0))


def _matches(n=200, outliers=60, seed=0):
    rng = np.random.default_rng(seed)
    src = np.column_stack([rng.uniform(250000, 250080, n), rng.uniform(2650000, 2650060, n)])
    dst = np.column_stack(TRUE.apply(src[:, 0], src[:, 1])) + rng.normal(0, 0.01, (n, 2))
    cls = rng.integers(1, 14, n)
    dst_cls = cls.copy()
    dst[:outliers] += rng.uniform(-3, 3, (outliers, 2))   # wrong matches
    dst_cls[:20] = (cls[:20] % 13) + 1                    # some with the wrong class too
    return Matches(src, dst, rng.uniform(0.2, 1, n), cls, dst_cls, ["test"] * n)


def test_semantic_then_ransac_keeps_exactly_the_true_matches():
    m = _matches()
    r = filter_matches(m, threshold=0.05)
    assert r.reason[:20] == ["semantic"] * 20
    truly_bad = np.hypot(*(m.dst - np.column_stack(TRUE.apply(*m.src.T))).T) > 0.05
    assert not (r.kept & truly_bad).any()
    assert r.kept[60:].mean() > 0.97
    assert r.counts["by_reason"]["semantic"] == 20 and r.counts["kept"] == int(r.kept.sum())
    assert np.abs(np.array(r.transform.apply(250040, 2650030)) -
                  np.array(TRUE.apply(250040, 2650030))).max() < 0.01


def test_prior_and_poor_class_reasons():
    m = _matches()
    m.dst[100] = m.src[100] + [5.0, 0.0]
    m.src_class[101] = m.dst_class[101] = 8       # edge line: a poor anchor
    r = filter_matches(m, drop_classes=(8,), max_offset=2.0, threshold=0.05)
    assert r.reason[100] == "prior" and r.reason[101] == "poor_class"


def test_too_few_matches_error_names_counts_and_the_main_cause():
    r = filter_matches(_matches(n=30, outliers=28), threshold=0.05)
    with pytest.raises(RefusedError, match=r"only \d+ of 30 matches survived.*'semantic': 20.*"
                                          r"Most likely the classes at the two ends disagree"):
        require_matches(r, 10)
    m = _matches(n=60, outliers=58)
    m.dst_class = m.src_class.copy()                  # now RANSAC rejects most
    with pytest.raises(RefusedError, match=r"Most likely the matches agree on no one "
                                          r"transform: raise the RANSAC threshold \(THRESHOLD"):
        require_matches(filter_matches(m, threshold=0.05), 10)
    for n in (0, 3):            # none found, or a few that all survive
        few = _matches(n=n, outliers=0)
        few.dst_class = few.src_class.copy()
        with pytest.raises(RefusedError, match="too few matches were found.*MATCH_ON=original"):
            require_matches(filter_matches(few), 6)


def test_match_layer_round_trip(tmp_path):
    m = _matches(n=10, outliers=0)
    write_matches(tmp_path / "m.gpkg", m, crs_wkt("EPSG:3826"))
    back, crs = read_matches(tmp_path / "m.gpkg")
    assert np.allclose(back.src, m.src) and list(back.dst_class) == list(m.dst_class)


def _las(path, n=5000):
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.offsets = [250000.0, 2650000.0, 0.0]
    header.scales = [0.001, 0.001, 0.001]
    las = laspy.LasData(header)
    rng = np.random.default_rng(1)
    las.x = rng.uniform(250000, 250080, n)
    las.y = rng.uniform(2650000, 2650060, n)
    las.z = rng.uniform(19, 21, n)
    las.intensity = rng.integers(0, 65535, n)
    las.gps_time = np.arange(n, dtype=float)
    las.write(str(path))
    return las


def test_las_copy_moves_xy_keeps_everything_else(tmp_path):
    src = _las(tmp_path / "in.laz")
    n = apply_to_las(tmp_path / "in.laz", tmp_path / "out.laz", TRUE, chunk_size=1500)
    out = laspy.read(str(tmp_path / "out.laz"))
    ex, ey = TRUE.apply(src.x, src.y)
    assert n == 5000 and np.abs(out.x - ex).max() < 0.0011 and np.abs(out.y - ey).max() < 0.0011
    assert np.array_equal(out.z, src.z) and np.array_equal(out.intensity, src.intensity)
    assert np.array_equal(out.gps_time, src.gps_time)
    assert out.header.x_min == pytest.approx(out.x.min(), abs=0.001)


def test_las_refuses_to_write_over_its_input(tmp_path):
    _las(tmp_path / "in.laz")
    with pytest.raises(InputError, match="also an input"):
        apply_to_las(tmp_path / "in.laz", tmp_path / "in.laz", TRUE)


def test_raster_copy_carries_the_affine_in_its_geotransform(tmp_path):
    ds = gdal.GetDriverByName("GTiff").Create(str(tmp_path / "r.tif"), 40, 30, 1)
    ds.SetGeoTransform((250000.0, 0.5, 0, 2650030.0, 0, -0.5))
    ds.GetRasterBand(1).WriteArray(np.arange(1200, dtype=np.uint8).reshape(30, 40))
    ds = None
    apply_to_raster(tmp_path / "r.tif", tmp_path / "o.tif", TRUE)
    out = gdal.Open(str(tmp_path / "o.tif"))
    g = out.GetGeoTransform()
    col, row = 7.5, 12.5
    got = (g[0] + col * g[1] + row * g[2], g[3] + col * g[4] + row * g[5])
    assert np.allclose(got, TRUE.apply(250000 + col * 0.5, 2650030 - row * 0.5), atol=1e-6)
    assert np.array_equal(out.ReadAsArray(), np.arange(1200, dtype=np.uint8).reshape(30, 40))


def test_vector_copy_and_pdal_matrix(tmp_path):
    write_layer(tmp_path / "v.gpkg", "pts", "Point", [("k", int)],
                [(Point(250010, 2650010), {"k": 1})])
    apply_to_vector(tmp_path / "v.gpkg", tmp_path / "w.gpkg", TRUE)
    (geom, attrs), = read_layer(tmp_path / "w.gpkg")[0]
    p = wkb.loads(geom)
    assert np.allclose((p.x, p.y), TRUE.apply(250010, 2650010)) and attrs["k"] == 1
    m = np.array(pdal_matrix(TRUE).split(), float).reshape(4, 4)
    assert np.allclose(m @ [250010, 2650010, 5, 1], [*TRUE.apply(250010, 2650010), 5, 1])
