"""Stage 1, point cloud → ground intensity raster: ground filter, grid, statistics, TIN fill,
encoding, tiling, errors, cancel, and the IGN Montpellier sample."""
import os
import subprocess
import sys
import textwrap

import laspy
import numpy as np
import pyproj
import pytest
from osgeo import gdal, osr
from scipy import ndimage

from semantic_registration.core import threads
from semantic_registration.core.errors import Cancelled, CrsError, InputError, OverlapError
from semantic_registration.core.progress import Progress
from semantic_registration.core.raster_io import crs_wkt, raster_grid, same_crs
from semantic_registration.core.rasterize import reading, rasterize_pointcloud
from semantic_registration.core.rasterize.fill import gap_cells
from semantic_registration.core.rasterize.ground import CsfParams, CsfTile
from semantic_registration.core.rasterize.lasio import Tally, stream_points

gdal.UseExceptions()
X0, Y0 = 500000.0, 4000000.0        # EPSG:32631 coordinates of the synthetic block
ASPHALT, PAINT = 300, 1500


# ---------------------------------------------------------------- synthetic inputs

def _ground_z(x, y):
    """A road climbing 4 % along x with a 2 % camber off its crown at y = 0."""
    return 50.0 + 0.04 * x - 0.02 * np.abs(y)


def _stripes(x, y):
    """Two edge lines 0.15 m wide and crossing bars 0.5 m wide every 10 m."""
    return (np.abs(np.abs(y) - 3.5) < 0.075) | ((np.abs(y) < 3.0) & (x % 10.0 < 0.5))


def _road_block(seed=0, length=40.0, width=20.0, density=120.0):
    """(x, y, z, intensity, truth) of a sloped cambered road with cars and trees; truth is
    2 for ground. Cars hide the ground under them, as in a real drive."""
    rng = np.random.default_rng(seed)
    n = int(length * width * density)
    x, y = rng.uniform(0, length, n), rng.uniform(-width / 2, width / 2, n)
    cars = [(8.0, -5.0), (21.0, 5.0), (33.0, -2.0)]
    seen = np.ones(n, bool)
    for cx, cy in cars:
        seen &= ~((np.abs(x - cx) < 2.3) & (np.abs(y - cy) < 0.9))
    x, y = x[seen], y[seen]
    z = _ground_z(x, y) + rng.normal(0, 0.01, len(x))
    inten = np.where(_stripes(x, y), rng.normal(PAINT, 80, len(x)),
                     rng.normal(ASPHALT, 30, len(x)))
    parts = [(x, y, z, inten, np.full(len(x), 2))]
    for cx, cy in cars:          # roof and sides, 0.3-1.5 m above the road
        m = int(4.6 * 1.8 * density * 2)
        bx, by = cx + rng.uniform(-2.3, 2.3, m), cy + rng.uniform(-0.9, 0.9, m)
        h = np.where(rng.random(m) < 0.6, 1.5, rng.uniform(0.3, 1.5, m))
        parts.append((bx, by, _ground_z(bx, by) + h, rng.normal(800, 100, m), np.full(m, 20)))
    for tx in np.arange(4.0, length, 12.0):   # crowns of trees over the kerb, and trunks
        m = int(density * 10)
        th, ph = rng.uniform(0, 2 * np.pi, m), np.arccos(rng.uniform(-1, 1, m))
        ty = width / 2 - 1.5
        bx = np.r_[tx + 2.5 * np.sin(ph) * np.cos(th), tx + rng.normal(0, 0.1, m // 5)]
        by = np.r_[ty + 2.5 * np.sin(ph) * np.sin(th), ty + rng.normal(0, 0.1, m // 5)]
        bz = _ground_z(tx, ty) + np.r_[5.0 + 2.5 * np.cos(ph), rng.uniform(0.3, 4.0, m // 5)]
        parts.append((bx, by, bz, rng.normal(500, 80, len(bx)), np.full(len(bx), 5)))
    x, y, z, inten, truth = (np.concatenate(v) for v in zip(*parts))
    return x + X0, y + Y0, z, np.clip(inten, 1, 65535).astype(np.uint16), truth


def _write_las(path, x, y, z, intensity, classification=None, crs="EPSG:32631",
               point_format=3, version="1.2"):
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = [0.001] * 3
    header.offsets = [np.floor(np.min(x)) if len(x) else 0.0,
                      np.floor(np.min(y)) if len(y) else 0.0, 0.0]
    if crs:
        header.add_crs(pyproj.CRS(crs))
    las = laspy.LasData(header)
    las.x, las.y, las.z = x, y, z
    las.intensity = intensity
    if classification is not None:
        las.classification = np.asarray(classification, np.uint8)
    las.write(str(path))
    return str(path)


def _block_file(folder, name="block.laz", **kwargs):
    x, y, z, inten, _ = _road_block()
    return _write_las(os.path.join(folder, name), x, y, z, inten, **kwargs)


def _reference(path, x0, y0, cell, width, height, crs="EPSG:32631"):
    ds = gdal.GetDriverByName("GTiff").Create(str(path), width, height, 1, gdal.GDT_Byte)
    ds.SetGeoTransform((x0, cell, 0.0, y0, 0.0, -cell))
    ds.SetProjection(crs_wkt(crs))
    ds.GetRasterBand(1).Fill(128)
    ds = None
    return str(path)


def _read(path):
    ds = gdal.Open(str(path))
    return ds.ReadAsArray(), ds


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    return _block_file(str(tmp_path_factory.mktemp("block")))


# ---------------------------------------------------------------- ground filter

def _csf(x, y, z):
    """Ground mask of points held in memory, as the stage computes it per tile."""
    csf = CsfTile(x.min(), y.min(), x.max(), y.max(), CsfParams())
    csf.add(x, y, z)
    csf.fit()
    return csf.is_ground(x, y, z)


def test_csf_removes_cars_and_trees_and_keeps_the_sloped_cambered_road():
    x, y, z, _, truth = _road_block(seed=3)
    x, y = x - X0, y - Y0
    ground = _csf(x, y, z)
    assert ground[truth == 2].mean() >= 0.98
    assert 1 - ground[truth != 2].mean() >= 0.95


def test_csf_on_a_simulated_drive_and_its_markings_are_bright(tmp_path):
    lidar = pytest.importorskip("semantic_registration.core.synthetic.lidar")
    from semantic_registration.core.synthetic.layout import LANE_W, make_layout
    from semantic_registration.core.synthetic.paint import paint_rasters
    from semantic_registration.core.transform import Affine

    lay = make_layout(seed=1, length=40.0)
    cloud = str(tmp_path / "drive.laz")
    lidar.simulate_drive(lay, cloud, misalignment=Affine(), crs_wkt=crs_wkt("EPSG:3826"),
                         density=300)
    las = laspy.read(cloud)
    x, y, z = las.x - las.header.mins[0], las.y - las.header.mins[1], np.asarray(las.z)
    truth = np.asarray(las.truth_class)
    ground = _csf(x, y, z)
    assert ground[truth == 2].mean() >= 0.98 and 1 - ground[truth != 2].mean() >= 0.95

    out = tmp_path / "drive.tif"
    summary = rasterize_pointcloud([cloud], out, cell_size=0.1)
    assert abs(summary["ground_points"] - np.count_nonzero(truth == 2)) \
        <= 0.03 * np.count_nonzero(truth == 2)
    bands, ds = _read(out)
    grid = raster_grid(ds)
    cover, _ = paint_rasters(lay, grid)
    x, y = grid.to_map(*np.meshgrid(np.arange(grid.width) + 0.5, np.arange(grid.height) + 0.5))
    # compare at like ranges: intensity falls off with range, so stay within 4 m of the van
    near = (np.abs(y - (lay.road_y - LANE_W / 2)) < 4.0) & (bands[0] != -9999)
    paint = (cover > 0.6) & near
    asphalt = ~ndimage.binary_dilation(cover > 0, iterations=3) & lay.on_carriageway(x, y) \
        & near
    assert paint.sum() > 200 and asphalt.sum() > 10_000
    assert np.median(bands[0][paint]) >= 3 * np.median(bands[0][asphalt])


# ---------------------------------------------------------------- grid and file

def test_output_is_a_tiled_compressed_geotiff_with_intensity_and_counts(block, tmp_path):
    out = tmp_path / "out.tif"
    summary = rasterize_pointcloud([block], out, cell_size=0.1)
    bands, ds = _read(out)
    assert ds.RasterCount == 2 and bands.dtype == np.float32
    assert ds.GetRasterBand(1).GetNoDataValue() == -9999
    assert [ds.GetRasterBand(b).GetDescription() for b in (1, 2)] == ["intensity",
                                                                       "point_count"]
    structure = ds.GetMetadata("IMAGE_STRUCTURE")
    assert structure["COMPRESSION"] == "DEFLATE"
    assert ds.GetRasterBand(1).GetBlockSize() == [512, 512]
    assert same_crs(ds.GetProjection(), crs_wkt("EPSG:32631"))
    assert ds.GetGeoTransform() == tuple(summary["grid"]["geotransform"])
    assert int(bands[1].sum()) == summary["ground_points"]
    assert summary["cells_with_data"] == np.count_nonzero(bands[1])
    assert summary["cells_with_data"] + summary["filled_cells"] \
        == np.count_nonzero(bands[0] != -9999)


def test_grid_snaps_to_the_reference_pixels_over_the_overlap(block, tmp_path):
    # a reference with an odd origin and pixel, covering the middle of the block
    ref = _reference(tmp_path / "ref.tif", X0 + 10.013, Y0 + 6.007, 0.07, 300, 150)
    out = tmp_path / "out.tif"
    rasterize_pointcloud([block], out, reference=ref)
    ref_grid, grid = raster_grid(ref), raster_grid(str(out))
    assert (grid.dx, grid.dy) == (ref_grid.dx, ref_grid.dy)
    col, row = ref_grid.to_pixel(grid.x0, grid.y0)
    assert abs(col - round(col)) < 1e-6 and abs(row - round(row)) < 1e-6
    assert grid.bounds == pytest.approx(ref_grid.bounds, abs=1e-6)  # block covers the ref
    assert same_crs(grid.crs_wkt, ref_grid.crs_wkt)

    out2 = tmp_path / "out2.tif"     # a coarser cell, still on the reference's edges
    rasterize_pointcloud([block], out2, reference=ref, cell_size=0.14)
    grid2 = raster_grid(str(out2))
    assert grid2.dx == pytest.approx(0.14)
    col, row = ref_grid.to_pixel(grid2.x0, grid2.y0)
    assert abs(col - round(col)) < 1e-6 and abs(row - round(row)) < 1e-6


def test_grid_without_reference_covers_the_data_or_the_extent(block, tmp_path):
    out = tmp_path / "out.tif"
    summary = rasterize_pointcloud([block], out, cell_size=0.25,
                                   extent=(X0 + 5, Y0 - 3, X0 + 15, Y0 + 3))
    assert (summary["grid"]["width"], summary["grid"]["height"]) == (40, 24)
    assert summary["grid"]["x0"] == X0 + 5 and summary["grid"]["y0"] == Y0 + 3


# ---------------------------------------------------------------- values

def _cells_file(folder, points, crs="EPSG:32631"):
    """Points at given (x, y) offsets with given intensities, on flat ground."""
    xy = np.array([p[:2] for p in points], float)
    inten = np.array([p[2] for p in points], np.uint16)
    return _write_las(os.path.join(folder, "cells.las"), X0 + xy[:, 0], Y0 + xy[:, 1],
                      np.full(len(xy), 10.0), inten, crs=crs)


@pytest.mark.parametrize("statistic, expected", [("mean", (300, 200, 50)),
                                                 ("max", (600, 300, 50)),
                                                 ("median", (200, 200, 50))])
def test_cell_statistics(tmp_path, statistic, expected):
    path = _cells_file(str(tmp_path), [(0.5, 0.5, 100), (0.2, 0.7, 200), (0.9, 0.1, 600),
                                       (1.5, 0.5, 100), (1.4, 0.6, 300),
                                       (2.5, 0.5, 50)])
    out = tmp_path / "out.tif"
    rasterize_pointcloud([path], out, cell_size=1.0, extent=(X0, Y0, X0 + 3, Y0 + 1),
                         ground="none", statistic=statistic, max_gap=0, max_filter=0)
    bands, _ = _read(out)
    assert tuple(bands[0, 0]) == expected
    assert tuple(bands[1, 0]) == (3, 2, 1)


def _plane_with_holes(folder):
    """One point per 0.1 m cell, intensity 100 + 20·col, with a 2-cell strip and a 12×12
    hole left empty. Returns (path, strip mask, hole mask) on the 80×60 cell grid."""
    rows, cols = np.mgrid[0:60, 0:80]
    strip = (cols >= 20) & (cols < 22) & (rows >= 5) & (rows < 55)
    hole = (cols >= 50) & (cols < 62) & (rows >= 20) & (rows < 32)
    keep = ~(strip | hole)
    x, y = X0 + (cols[keep] + 0.5) * 0.1, Y0 + 6.0 - (rows[keep] + 0.5) * 0.1
    path = _write_las(os.path.join(folder, "plane.las"), x, y, np.full(len(x), 10.0),
                      (100 + 20 * cols[keep]).astype(np.uint16))
    return path, strip, hole


@pytest.mark.parametrize("max_gap, gap_unit", [(3, "cells"), (0.3, "m")])
def test_tin_fills_narrow_gaps_linearly_and_leaves_wide_ones_nodata(tmp_path, max_gap,
                                                                    gap_unit):
    path, strip, hole = _plane_with_holes(str(tmp_path))
    out = tmp_path / "out.tif"
    summary = rasterize_pointcloud([path], out, cell_size=0.1, ground="none", max_gap=max_gap,
                                   gap_unit=gap_unit, max_filter=0)
    bands, _ = _read(out)
    cols = np.mgrid[0:60, 0:80][1]
    assert np.allclose(bands[0][strip], 100 + 20 * cols[strip], atol=0.5)
    assert np.all(bands[0][hole] == -9999)
    assert summary["filled_cells"] == strip.sum()
    assert np.all(bands[1][strip] == 0)           # filled cells hold no point


def test_gap_cells_fill_exactly_the_gaps_up_to_max_gap():
    for size in range(1, 8):
        has = np.ones((30, 30), bool)
        has[10:10 + size, 10:10 + size] = False
        assert gap_cells(has, 4)[10:10 + size, 10:10 + size].all() == (size <= 4)


def test_max_filter_brightens_thin_lines_without_growing_the_footprint(tmp_path):
    path, strip, hole = _plane_with_holes(str(tmp_path))
    plain, filtered = tmp_path / "plain.tif", tmp_path / "filtered.tif"
    rasterize_pointcloud([path], plain, cell_size=0.1, ground="none", max_filter=0)
    rasterize_pointcloud([path], filtered, cell_size=0.1, ground="none", max_filter=3)
    a, b = _read(plain)[0][0], _read(filtered)[0][0]
    assert np.array_equal(a == -9999, b == -9999)
    inner = (a != -9999) & ndimage.binary_erosion(a != -9999, iterations=2)
    assert np.allclose(b[inner], a[inner] + 20, atol=0.5)  # the right neighbour is brighter


def test_normalize_stretches_to_uint8_with_zero_as_nodata(block, tmp_path):
    out = tmp_path / "out.tif"
    summary = rasterize_pointcloud([block], out, cell_size=0.1, normalize="uint8")
    bands, ds = _read(out)
    assert bands.dtype == np.uint8 and ds.GetRasterBand(1).GetNoDataValue() == 0
    valid = bands[0] > 0
    assert bands[0][valid].min() >= 1 and bands[0][valid].max() == 255
    lo, hi = summary["stretch"]
    assert ASPHALT - 100 < lo < ASPHALT and ASPHALT < hi <= PAINT + 300
    x, y = raster_grid(ds).to_map(*np.meshgrid(np.arange(ds.RasterXSize) + 0.5,
                                               np.arange(ds.RasterYSize) + 0.5))
    paint = ndimage.binary_erosion(_stripes(x - X0, y - Y0), iterations=1) & valid
    assert np.median(bands[0][paint]) == 255


# ---------------------------------------------------------------- tiles and mosaics

@pytest.mark.parametrize("ground", ["none", "csf"])
def test_small_tiles_give_the_same_raster_as_one_tile(block, tmp_path, ground):
    one, many = tmp_path / "one.tif", tmp_path / "many.tif"
    rasterize_pointcloud([block], one, cell_size=0.1, ground=ground)
    summary = rasterize_pointcloud([block], many, cell_size=0.1, ground=ground, tile_cells=64)
    assert summary["tiles"] >= 6 and summary["tile_cells"] == (64 if ground == "none" else 150)
    a, b = _read(one)[0], _read(many)[0]
    assert np.array_equal(a[1], b[1])                        # the same ground points
    assert (np.abs(a[0] - b[0]) <= 1.0).mean() > 0.999      # fill ties: a few cells


def test_tiles_on_threads_leave_stdout_as_it_was(block, tmp_path):
    # CSF's chatter is silenced on file descriptor 1, which every thread shares
    before = os.fstat(1)
    summary = rasterize_pointcloud([block], tmp_path / "t.tif", cell_size=0.1, tile_cells=32)
    after = os.fstat(1)
    assert summary["tiles"] >= 6
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)


def test_same_input_gives_the_same_raster(block, tmp_path):
    rasterize_pointcloud([block], tmp_path / "a.tif", cell_size=0.1)
    rasterize_pointcloud([block], tmp_path / "b.tif", cell_size=0.1)
    assert np.array_equal(_read(tmp_path / "a.tif")[0], _read(tmp_path / "b.tif")[0])


def test_several_files_mosaic_like_one(tmp_path):
    x, y, z, inten, _ = _road_block()
    whole = _write_las(tmp_path / "whole.laz", x, y, z, inten)
    parts = [_write_las(tmp_path / f"part{k}.laz", x[m], y[m], z[m], inten[m])
             for k, m in enumerate([x < X0 + 13, (x >= X0 + 13) & (x < X0 + 27), x >= X0 + 27])]
    one, mosaic = tmp_path / "one.tif", tmp_path / "mosaic.tif"
    extent = (X0, Y0 - 10, X0 + 40, Y0 + 10)
    rasterize_pointcloud([whole], one, cell_size=0.1, extent=extent)
    summary = rasterize_pointcloud(parts, mosaic, cell_size=0.1, extent=extent)
    assert summary["points_read"] == len(x)
    a, b = _read(one)[0], _read(mosaic)[0]
    assert np.array_equal(a[1], b[1])
    assert (np.abs(a[0] - b[0]) <= 1.0).mean() > 0.999


def test_parts_read_on_a_worker_process_give_the_same_raster(block, tmp_path, monkeypatch):
    """Parts that start inside a LAZ chunk, read here and on a worker process at once: every
    point once, the same raster as one reader."""
    one, parts = tmp_path / "one.tif", tmp_path / "parts.tif"
    whole = rasterize_pointcloud([block], one, cell_size=0.1)
    monkeypatch.setattr(reading, "PART_POINTS", 23_456)
    split = rasterize_pointcloud([block], parts, cell_size=0.1)
    assert whole["reading_processes"] == 1 and split["reading_processes"] == 2
    assert split["points_read"] == whole["points_read"] == laspy.read(block).header.point_count
    a, b = _read(one)[0], _read(parts)[0]
    assert np.array_equal(a[1], b[1])
    assert np.allclose(a[0], b[0], rtol=1e-6, atol=0)


def test_parts_moved_into_the_references_crs_on_a_worker_match_one_reader(block, tmp_path,
                                                                          monkeypatch):
    """The worker builds its own PROJ transformation from the reprojection it is sent."""
    cx, cy = pyproj.Transformer.from_crs(32631, 2154, always_xy=True).transform(X0 + 20, Y0)
    ref = _reference(tmp_path / "lambert.tif", np.floor(cx) - 30, np.floor(cy) + 20, 0.1, 600,
                     400, crs="EPSG:2154")
    monkeypatch.setattr(threads, "THREADS", 1)          # one reader, here
    alone = rasterize_pointcloud([block], tmp_path / "alone.tif", reference=ref, reproject=True)
    monkeypatch.setattr(threads, "THREADS", 2)
    monkeypatch.setattr(reading, "PART_POINTS", 20_000)
    split = rasterize_pointcloud([block], tmp_path / "split.tif", reference=ref, reproject=True)
    assert alone["reading_processes"] == 1 and split["reading_processes"] == 2
    a, b = _read(tmp_path / "alone.tif")[0], _read(tmp_path / "split.tif")[0]
    assert (a[1] > 0).sum() > 50_000 and np.array_equal(a[1], b[1])
    assert np.allclose(a[0], b[0], rtol=1e-6, atol=0)


def test_a_corrupt_part_on_a_worker_names_the_file_and_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(reading, "PART_POINTS", 20_000)
    kwargs, error, name = _case_truncated(str(tmp_path))
    work, out = tmp_path / "work", tmp_path / "out"
    work.mkdir()
    with pytest.raises(error, match=name):
        rasterize_pointcloud(kwargs["paths"], out / "out.tif", cell_size=0.1,
                             temp_dir=str(work))
    assert not out.exists() and os.listdir(work) == []


def test_a_script_without_a_main_guard_runs_once(block, tmp_path):
    """Worker processes start without importing the caller's script: one without an
    `if __name__ == "__main__":` guard is not run again in each of them."""
    log = tmp_path / "runs.txt"
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(f"""
        from semantic_registration.core.rasterize import reading, rasterize_pointcloud
        with open({str(log)!r}, "a") as fh:
            fh.write("run\\n")
        reading.PART_POINTS = 20_000
        summary = rasterize_pointcloud([{block!r}], {str(tmp_path / "out.tif")!r},
                                       cell_size=0.1)
        print(summary["reading_processes"])
    """))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "2" and log.read_text() == "run\n"


def test_files_off_the_reference_are_not_read(block, tmp_path):
    far = _write_las(tmp_path / "far.laz", np.array([X0 + 900.0, X0 + 901.0]),
                     np.array([Y0, Y0 + 1.0]), np.array([50.0, 50.0]),
                     np.array([0, 0], np.uint16))   # zero intensity: an error, were it read
    ref = _reference(tmp_path / "ref.tif", X0 + 5, Y0 + 5, 0.1, 100, 100)
    summary = rasterize_pointcloud([block, far], tmp_path / "out.tif", reference=ref)
    assert summary["files_skipped"] == [far]


@pytest.mark.parametrize("version, point_format, suffix", [("1.2", 0, ".las"), ("1.3", 1, ".laz"),
                                                            ("1.4", 6, ".las"),
                                                            ("1.4", 8, ".laz")])
def test_any_las_version_and_point_format(tmp_path, version, point_format, suffix):
    x, y, z, inten, _ = _road_block()
    reference = _write_las(tmp_path / "ref.laz", x, y, z, inten)
    other = _write_las(tmp_path / f"other{suffix}", x, y, z, inten, version=version,
                       point_format=point_format)   # 1.4 stores the CRS as WKT, not GeoKeys
    a, b = tmp_path / "a.tif", tmp_path / "b.tif"
    rasterize_pointcloud([reference], a, cell_size=0.2, ground="none")
    rasterize_pointcloud([other], b, cell_size=0.2, ground="none")
    assert np.array_equal(_read(a)[0], _read(b)[0])


def test_a_layered_laz_decodes_what_rasterizing_needs_as_a_full_read_does(tmp_path):
    """LAS 1.4 LAZ: the layers stream_points skips (GPS time, user data, scan angle, ...) leave
    every field it yields as a full decode gives it, withheld flags and classes included."""
    rng = np.random.default_rng(3)
    x, y, z, inten, truth = _road_block()
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales, header.offsets = [0.001] * 3, [np.floor(x.min()), np.floor(y.min()), 0.0]
    las = laspy.LasData(header)
    las.x, las.y, las.z, las.intensity, las.classification = x, y, z, inten, truth
    las.withheld = rng.random(len(x)) < 0.1
    las.gps_time = rng.random(len(x)) * 100
    las.user_data = rng.integers(0, 255, len(x))
    path = str(tmp_path / "layered.laz")
    las.write(path)
    full = laspy.read(path)
    got = list(stream_points(path, 10_000, Tally()))
    assert len(got) > 1
    for name in ("x", "y", "z", "intensity", "classification", "withheld"):
        assert np.array_equal(np.concatenate([getattr(p, name) for p in got]),
                              np.asarray(full[name], dtype=getattr(got[0], name).dtype)), name


def test_classification_ground_uses_class_two(tmp_path):
    x, y, z, inten, truth = _road_block()
    path = _write_las(tmp_path / "classified.laz", x, y, z, inten, classification=truth)
    summary = rasterize_pointcloud([path], tmp_path / "out.tif", cell_size=0.1,
                                   ground="classification")
    assert summary["points_used"] == np.count_nonzero(truth == 2)


def test_crs_parameter_overrides_a_missing_crs(tmp_path):
    x, y, z, inten, _ = _road_block()
    path = _write_las(tmp_path / "nocrs.laz", x, y, z, inten, crs=None)
    out = tmp_path / "out.tif"
    rasterize_pointcloud([path], out, cell_size=0.2, crs="EPSG:32631")
    srs = osr.SpatialReference(_read(out)[1].GetProjection())
    assert srs.GetAuthorityCode(None) == "32631"


# ---------------------------------------------------------------- errors and cancel

def _case_no_crs(d):
    x, y, z, i, _ = _road_block()
    return dict(paths=[_write_las(f"{d}/nocrs.laz", x, y, z, i, crs=None)]), CrsError, \
        "nocrs.laz"


def _case_crs_disagree(d):
    x, y, z, i, _ = _road_block()
    a = _write_las(f"{d}/utm31.laz", x, y, z, i)
    b = _write_las(f"{d}/utm32.laz", x, y, z, i, crs="EPSG:32632")
    return dict(paths=[a, b]), CrsError, "utm32.laz"


def _case_zero_intensity(d):
    x, y, z, i, _ = _road_block()
    return dict(paths=[_write_las(f"{d}/dark.laz", x, y, z, np.zeros_like(i))]), InputError, \
        "dark.laz"


def _case_constant_intensity(d):
    x, y, z, i, _ = _road_block()
    return dict(paths=[_write_las(f"{d}/flat.laz", x, y, z, np.full_like(i, 700))]), \
        InputError, "flat.laz"


def _case_empty(d):
    empty = _write_las(f"{d}/empty.laz", np.array([]), np.array([]), np.array([]),
                       np.array([], np.uint16))
    return dict(paths=[empty]), InputError, "empty.laz"


def _case_garbage(d):
    with open(f"{d}/garbage.laz", "wb") as f:
        f.write(b"not a point cloud" * 100)
    return dict(paths=[f"{d}/garbage.laz"]), InputError, "garbage.laz"


def _case_truncated(d):
    whole = _block_file(d, "whole.laz")
    with open(whole, "rb") as f:
        data = f.read()
    with open(f"{d}/cut.laz", "wb") as f:
        f.write(data[:len(data) // 2])
    return dict(paths=[f"{d}/cut.laz"]), InputError, "cut.laz"


def _case_missing(d):
    return dict(paths=[f"{d}/nowhere.laz"]), InputError, "nowhere.laz"


def _case_no_class_two(d):
    x, y, z, i, _ = _road_block()
    path = _write_las(f"{d}/unclassified.laz", x, y, z, i, classification=np.ones(len(x)))
    return dict(paths=[path], ground="classification"), InputError, "unclassified.laz"


def _case_off_reference(d):
    ref = _reference(f"{d}/faraway.tif", X0 + 1000, Y0 + 1000, 0.1, 50, 50)
    return dict(paths=[_block_file(d)], reference=ref), OverlapError, "faraway.tif"


def _case_reference_crs(d):
    ref = _reference(f"{d}/otherzone.tif", X0, Y0 + 10, 0.1, 400, 200, crs="EPSG:32632")
    return dict(paths=[_block_file(d)], reference=ref), CrsError, "otherzone.tif"


ERROR_CASES = [_case_no_crs, _case_crs_disagree, _case_zero_intensity,
               _case_constant_intensity, _case_empty,
               _case_garbage, _case_truncated, _case_missing, _case_no_class_two,
               _case_off_reference, _case_reference_crs]


@pytest.mark.parametrize("case", ERROR_CASES, ids=lambda c: c.__name__[6:])
def test_bad_inputs_raise_naming_the_file_and_write_nothing(tmp_path, case):
    inputs = tmp_path / "in"
    inputs.mkdir()
    kwargs, error, name = case(str(inputs))
    out_dir = tmp_path / "out"
    paths = kwargs.pop("paths")
    kwargs.setdefault("cell_size", None if "reference" in kwargs else 0.1)
    with pytest.raises(error) as info:
        rasterize_pointcloud(paths, out_dir / "out.tif", **kwargs)
    assert name in str(info.value)
    assert not out_dir.exists() or os.listdir(out_dir) == []


def test_output_may_not_overwrite_an_input(block):
    with pytest.raises(InputError, match="also an input"):
        rasterize_pointcloud([block], block, cell_size=0.1)


# tiles go into the GeoTIFF as they are done; a stretch writes them after all tiles
@pytest.mark.parametrize("stop_at, normalize, writing, part",
                         [(20.0, "none", False, None), (20.0, "none", False, 20_000),
                          (70.0, "none", True, None), (96.0, "uint8", True, None)],
                         ids=["reading", "reading parts", "tiles", "writing a stretch"])
def test_cancel_leaves_no_output_and_no_temporary_files(block, tmp_path, monkeypatch, stop_at,
                                                        normalize, writing, part):
    if part:      # a worker process reads parts beside this one
        monkeypatch.setattr(reading, "PART_POINTS", part)
    seen = []
    progress = Progress(report=seen.append, is_cancelled=lambda: bool(seen)
                        and seen[-1] >= stop_at)
    out_dir, work = tmp_path / "out", tmp_path / "work"
    work.mkdir()
    with pytest.raises(Cancelled):
        rasterize_pointcloud([block], out_dir / "out.tif", cell_size=0.1, tile_cells=64,
                             chunk_size=20_000, temp_dir=str(work), normalize=normalize,
                             progress=progress)
    assert out_dir.exists() == writing        # the GeoTIFF had been started, then removed
    assert not out_dir.exists() or os.listdir(out_dir) == []
    assert os.listdir(work) == []


def test_progress_runs_to_100(block, tmp_path):
    seen = []
    rasterize_pointcloud([block], tmp_path / "out.tif", cell_size=0.1,
                         progress=Progress(report=seen.append))
    assert seen[-1] == 100.0 and seen == sorted(seen)


def test_progress_moves_within_a_tile(block, tmp_path):
    # tiles run on threads, yet a drive of one tile still reports as its chunks are binned
    seen = []
    summary = rasterize_pointcloud([block], tmp_path / "out.tif", cell_size=0.1,
                                   chunk_size=20_000, progress=Progress(report=seen.append))
    assert summary["tiles"] == 1
    assert len({p for p in seen if 50 < p < 95}) >= 3 and seen == sorted(seen)


# ---------------------------------------------------------------- real data (IGN)

def _ign(realdata):
    laz = sorted(str(p) for p in (realdata / "laz").glob("*.laz"))
    assert len(laz) == 6
    return laz, str(realdata / "test_data_rgb.tif")


def test_ign_tiles_land_on_the_ortho_grid(realdata, tmp_path):
    laz, ortho = _ign(realdata)
    out = tmp_path / "ign.tif"
    summary = rasterize_pointcloud(laz, out, reference=ortho, ground="classification")
    ref, grid = raster_grid(ortho), raster_grid(str(out))
    assert (grid.dx, grid.dy) == (ref.dx, ref.dy) and ref.dx == pytest.approx(0.2)
    col, row = ref.to_pixel(grid.x0, grid.y0)
    assert abs(col - round(col)) < 1e-9 and abs(row - round(row)) < 1e-9
    assert ref.bounds[0] <= grid.bounds[0] and grid.bounds[2] <= ref.bounds[2] + 1e-9
    assert grid.width >= ref.width - 1 and grid.height >= ref.height - 1
    assert same_crs(grid.crs_wkt, ref.crs_wkt)
    # one tile lies entirely west of the ortho and is not read
    assert [os.path.basename(p) for p in summary["files_skipped"]] == [
        "test_data_77050_627755_LA93_IGN69.laz"]
    assert 0.2 < summary["cells_with_data"] / summary["cells"] < 0.5


def test_ign_lane_lines_run_along_the_boulevard(realdata, tmp_path):
    """Averaged along the boulevard's bearing, the lane lines make a sharp profile across it;
    averaged along any bearing 15° or more off, they blur away."""
    laz, _ = _ign(realdata)
    out = tmp_path / "ign.tif"
    rasterize_pointcloud(laz, out, cell_size=0.2)   # CSF, TIN, max filter: the defaults
    bands, ds = _read(out)
    rows, cols = np.nonzero(bands[0] != -9999)
    x, y = raster_grid(ds).to_map(cols + 0.5, rows + 0.5)
    centre = (770552.5, 6277547.9)                  # on the boulevard (bearing -38.5°)
    near = np.hypot(x - centre[0], y - centre[1]) < 30.0
    values = bands[0][rows, cols][near]

    def sharpness(bearing):
        t = np.radians(bearing)
        across = -(x[near] - centre[0]) * np.sin(t) + (y[near] - centre[1]) * np.cos(t)
        bins = np.floor((across + 30.0) / 0.2).astype(int)
        n = np.bincount(bins)
        profile = np.bincount(bins, values) / np.maximum(n, 1)
        detail = profile - ndimage.uniform_filter1d(profile, 9)
        return np.std(detail[n > 100])

    along = sharpness(-38.5)
    off = max(sharpness(-38.5 + d) for d in (-21, -18, -15, 15, 18, 21))
    assert along > 1.8 * off
