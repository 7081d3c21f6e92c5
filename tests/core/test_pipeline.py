"""core.pipeline.register: the whole chain on a small synthetic scene, and its failure modes."""
import json
import shutil
from pathlib import Path

import laspy
import numpy as np
import pytest
from osgeo import gdal

from semantic_registration.core.controlpoints import read_gpkg
from semantic_registration.core.errors import CrsError, InputError, OverlapError, RefusedError
from semantic_registration.core.match.overlap import EDGE_MARGIN
from semantic_registration.core.pipeline import FILES, WINDOW_PAD, RegisterParams, register
from semantic_registration.core.synthetic.evaluate import run_errors
from semantic_registration.core.synthetic.scene import SceneParams, generate_scene


@pytest.fixture(scope="module")
def run(test_scene, tmp_path_factory):
    folder = tmp_path_factory.mktemp("register")
    points, _ = read_gpkg(test_scene["control_points"])
    paths, manifest = register(test_scene["ortho"], [test_scene["pointcloud"]], str(folder),
                               RegisterParams(control_points=points, write_registered=True))
    return paths, manifest


def test_the_registration_is_accurate(run, test_scene):
    """Against the scene's truth: check points, and the transform over the whole raster
    (4 cm cells, 300 points/m²: the test scene is coarse and sparse, hence 3 and 8 cm; a lock
    one stripe off is 80 cm)."""
    paths, manifest = run
    errors = run_errors(Path(test_scene["ortho"]).parent, Path(paths["transform"]).parent)
    assert errors["check"]["rmse_2d"] < 0.03
    assert errors["transform_max"] < 0.08 and errors["laz_max"] < 0.08
    assert manifest["verification"]["verdict"] == "ok"


def test_every_product_is_written(run):
    paths, manifest = run
    for key in FILES:
        assert Path(paths[key]).stat().st_size > 0, key
    assert Path(paths["registered"][0]).name == "pointcloud_registered.laz"
    assert set(manifest["timings_s"]) == {"rasterize", "segment_ortho", "segment_intensity",
                                          "align", "match", "filter", "estimate", "refine",
                                          "verify", "assess", "apply"}
    assert manifest["versions"]["semantic_registration"] == "0.1.0"
    assert manifest["stages"]["filter"]["kept"] >= 6
    doc = json.loads(Path(paths["transform"]).read_text())
    assert doc["crs"] == "EPSG:3826" and doc["direction"] == "pointcloud_to_reference"
    assert doc["refinement"]["applied"] and doc["refinement"]["aligned"] >= 6
    assert doc["verification"]["verdict"] == "ok" and doc["verification"]["reasons"] == []
    assert "Verification: <span" in Path(paths["report"]).read_text()


def test_semantic_rasters_share_the_ortho_grid(run, test_scene):
    paths, _ = run
    ortho = gdal.Open(test_scene["ortho"]).GetGeoTransform()
    sem = gdal.Open(paths["ortho_semantic"])
    assert sem.GetGeoTransform() == ortho and sem.GetRasterBand(1).DataType == gdal.GDT_Byte


def test_a_small_cloud_in_a_large_ortho_reads_only_the_window_around_it(test_scene, tmp_path):
    """The scene's ortho padded to 200 × 200 m (16 times its area): every stage works on the
    window the point cloud can lie on."""
    ds = gdal.Open(test_scene["ortho"])
    g = ds.GetGeoTransform()
    cx, cy = g[0] + g[1] * ds.RasterXSize / 2, g[3] + g[5] * ds.RasterYSize / 2
    big = str(tmp_path / "big.tif")
    gdal.Translate(big, ds, projWin=[cx - 100, cy + 100, cx + 100, cy - 100],
                   creationOptions=["TILED=YES", "COMPRESS=DEFLATE"])
    params = RegisterParams()
    paths, manifest = register(big, [test_scene["pointcloud"]], str(tmp_path / "run"), params)
    # the footprint (header bounds) and all the prior allows about its centre: any turn keeps
    # it within its circumscribed radius, plus the offset, the pad and a cell
    size = gdal.Info(big, format="json")["size"]
    with laspy.open(test_scene["pointcloud"]) as reader:
        (x0, y0), (x1, y1) = reader.header.mins[:2], reader.header.maxs[:2]
    reach = np.hypot(x1 - x0, y1 - y0) / 2 + params.max_offset * (1 + EDGE_MARGIN) + \
        WINDOW_PAD + g[1]
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    for key in ("ortho_semantic", "intensity"):
        sem = gdal.Open(paths[key])
        sg = sem.GetGeoTransform()
        left, top = sg[0], sg[3]
        right, bottom = left + sg[1] * sem.RasterXSize, top + sg[5] * sem.RasterYSize
        assert mx - reach <= left and right <= mx + reach, key
        assert my - reach <= bottom and top <= my + reach, key
        # on the ortho's own pixel grid
        col = (left - g[0]) / g[1]
        assert col == pytest.approx(round(col), abs=1e-6)
    sem = gdal.Open(paths["ortho_semantic"])
    assert sem.RasterXSize * sem.RasterYSize < 0.2 * size[0] * size[1]
    window = manifest["stages"]["ortho_window"]
    assert window["of"] == size and window["pixels"][2:] == [sem.RasterXSize, sem.RasterYSize]
    # as accurate as the unpadded run (test_the_registration_is_accurate)
    errors = run_errors(Path(test_scene["ortho"]).parent, Path(paths["transform"]).parent)
    assert errors["transform_max"] < 0.08 and manifest["verification"]["verdict"] == "ok"
    assert not list((tmp_path / "run").glob("*.vrt"))     # the window was scratch


def test_a_point_cloud_in_another_crs_is_registered_in_the_orthos(test_scene, tmp_path):
    """The scene's LAZ delivered in UTM 51N (EPSG:32651) against its TWD97 / TM2 ortho: the
    points are moved into the ortho's CRS as they are read, the transform is as accurate as
    the same-CRS run's (test_the_registration_is_accurate), and the registered copy is in
    the ortho's CRS."""
    from semantic_registration.core.apply import apply_to_las
    from semantic_registration.core.transform import read_transform_json
    from semantic_registration.tests.core.crs_copies import reprojected

    (tmp_path / "utm").mkdir()
    utm = reprojected(test_scene["pointcloud"], tmp_path / "utm", 32651)
    paths, manifest = register(test_scene["ortho"], [utm], str(tmp_path / "run"))
    errors = run_errors(Path(test_scene["ortho"]).parent, Path(paths["transform"]).parent)
    assert errors["transform_max"] < 0.08 and manifest["verification"]["verdict"] == "ok"
    assert manifest["pointcloud_crs"] == "EPSG:32651"
    transform, crs, doc = read_transform_json(paths["transform"])
    assert crs == "EPSG:3826" and doc["pointcloud_crs"] == "EPSG:32651"
    out = tmp_path / "registered.laz"
    apply_to_las(utm, out, transform, crs=crs)
    registered, original = laspy.read(str(out)), laspy.read(test_scene["pointcloud"])
    assert registered.header.parse_crs().to_epsg() == 3826
    truth = read_transform_json(Path(test_scene["ortho"]).parent / "truth_transform.json")[0]
    tx, ty = truth.apply(np.asarray(original.x), np.asarray(original.y))
    assert np.hypot(registered.x - tx, registered.y - ty).max() < 0.08


def test_output_folder_holding_an_input_name_is_refused(test_scene, tmp_path):
    ortho = tmp_path / FILES["intensity"]
    shutil.copy(test_scene["ortho"], ortho)
    with pytest.raises(InputError, match="also an input"):
        register(str(ortho), [test_scene["pointcloud"]], str(tmp_path))
    assert not (tmp_path / FILES["transform"]).exists()


def test_point_cloud_outside_the_ortho_is_a_clear_error(test_scene, tmp_path):
    far = generate_scene(str(tmp_path / "far"), SceneParams.test(seed=4, origin=(260000.0,
                                                                                2650000.0)))
    with pytest.raises(OverlapError, match="overlap"):
        register(test_scene["ortho"], [far["pointcloud"]], str(tmp_path / "run"))
    assert not (tmp_path / "run" / FILES["transform"]).exists()


def _blank_copy(ortho, out, crs=True):
    """A grey raster on the ortho's grid: no marking anywhere."""
    src = gdal.Open(ortho)
    ds = gdal.GetDriverByName("GTiff").Create(str(out), src.RasterXSize, src.RasterYSize, 3)
    ds.SetGeoTransform(src.GetGeoTransform())
    if crs:
        ds.SetProjection(src.GetProjection())
    for b in range(1, 4):
        ds.GetRasterBand(b).WriteArray(np.full((src.RasterYSize, src.RasterXSize), 90, np.uint8))
    ds = None
    return str(out)


def test_no_markings_is_refused_naming_the_sensor_and_density(test_scene, tmp_path):
    blank = _blank_copy(test_scene["ortho"], tmp_path / "blank.tif")
    with pytest.raises(RefusedError, match=r"the reference semantic raster .* marks 0.0 m² of "
                       r"paint.*ground points per m².*MATCH_ON=original"):
        register(blank, [test_scene["pointcloud"]], str(tmp_path / "run"))
    assert not (tmp_path / "run" / FILES["transform"]).exists()
    manifest = json.loads((tmp_path / "run" / FILES["manifest"]).read_text())
    assert "too few road markings" in manifest["refused"] and "rasterize" in manifest["stages"]


def test_an_ortho_without_crs_is_refused(test_scene, tmp_path):
    bare = _blank_copy(test_scene["ortho"], tmp_path / "bare.tif", crs=False)
    with pytest.raises(CrsError, match="bare.tif has no CRS; assign it one"):
        register(bare, [test_scene["pointcloud"]], str(tmp_path / "run"))
    assert not (tmp_path / "run").exists()      # refused before anything was made


def test_an_output_folder_that_is_a_file_is_refused(test_scene, tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("not a folder")
    with pytest.raises(InputError, match="is an existing file; choose a folder"):
        register(test_scene["ortho"], [test_scene["pointcloud"]], str(taken))
    assert taken.read_text() == "not a folder"


@pytest.mark.slow
@pytest.mark.parametrize("rotation", [0.3, 12.0])
def test_one_zebra_crossing_and_a_few_markings_register_within_2_cm(rotation, tmp_path):
    """A straight road whose only strong anchor is one zebra crossing, with arrows, dashes, a
    stop line and edge lines: the crossing's stripes must not decide the alignment alone."""
    scene = generate_scene(str(tmp_path / "scene"), SceneParams(
        seed=4, length=40.0, cell=0.02, density=1000.0, layout="straight",
        rotation_deg=rotation, shift=(1.2, -0.8)))
    points, _ = read_gpkg(scene["control_points"])
    paths, manifest = register(scene["ortho"], [scene["pointcloud"]], str(tmp_path / "run"),
                               RegisterParams(control_points=points))
    errors = run_errors(tmp_path / "scene", tmp_path / "run")
    assert errors["check"]["rmse_2d"] <= 0.02 and errors["transform_max"] < 0.05
    assert manifest["verification"]["verdict"] == "ok"
    kept = manifest["stages"]["filter"]["kept_by_class"]
    assert len(kept) >= 3 and kept.get("pedestrian_crossing", 0) < sum(kept.values()) / 2


def test_a_prior_that_excludes_the_truth_is_refused(test_scene, tmp_path):
    """The scene is shifted by about 0.7 m: with MAX_OFFSET 0.2 m and no rotation the best
    alignment presses against the prior and cannot be trusted."""
    folder = tmp_path / "run"
    with pytest.raises(RefusedError, match="not accepted|matches survived|meet nowhere"):
        register(test_scene["ortho"], [test_scene["pointcloud"]], str(folder),
                 RegisterParams(max_offset=0.2, max_rotation=0.0))
    assert not (folder / FILES["transform"]).exists()
