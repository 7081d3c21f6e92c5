"""core.pipeline.register: the whole chain on a small synthetic scene, and its failure modes."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from osgeo import gdal

from semantic_registration.core.controlpoints import read_gpkg
from semantic_registration.core.errors import EstimationError, InputError, OverlapError
from semantic_registration.core.pipeline import FILES, RegisterParams, register
from semantic_registration.core.synthetic.scene import SceneParams, generate_scene


@pytest.fixture(scope="module")
def run(test_scene, tmp_path_factory):
    folder = tmp_path_factory.mktemp("register")
    points, _ = read_gpkg(test_scene["control_points"])
    paths, manifest = register(test_scene["ortho"], [test_scene["pointcloud"]], str(folder),
                               RegisterParams(control_points=points, write_registered=True))
    return paths, manifest


def test_every_product_is_written(run):
    paths, manifest = run
    for key in FILES:
        assert Path(paths[key]).stat().st_size > 0, key
    assert Path(paths["registered"][0]).name == "pointcloud_registered.laz"
    assert set(manifest["timings_s"]) == {"rasterize", "segment_ortho", "segment_intensity",
                                          "match", "filter", "estimate", "refine", "assess",
                                          "apply"}
    assert manifest["versions"]["semantic_registration"] == "0.1.0"
    assert manifest["stages"]["filter"]["kept"] >= 6
    doc = json.loads(Path(paths["transform"]).read_text())
    assert doc["crs"] == "EPSG:3826" and doc["direction"] == "pointcloud_to_reference"
    assert doc["refinement"]["applied"] and doc["refinement"]["aligned"] >= 6


def test_semantic_rasters_share_the_ortho_grid(run, test_scene):
    paths, _ = run
    ortho = gdal.Open(test_scene["ortho"]).GetGeoTransform()
    sem = gdal.Open(paths["ortho_semantic"])
    assert sem.GetGeoTransform() == ortho and sem.GetRasterBand(1).DataType == gdal.GDT_Byte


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


def test_no_markings_means_too_few_matches(test_scene, tmp_path):
    blank = tmp_path / "blank.tif"
    src = gdal.Open(test_scene["ortho"])
    ds = gdal.GetDriverByName("GTiff").Create(str(blank), src.RasterXSize, src.RasterYSize, 3)
    ds.SetGeoTransform(src.GetGeoTransform())
    ds.SetProjection(src.GetProjection())
    for b in range(1, 4):
        ds.GetRasterBand(b).WriteArray(np.full((src.RasterYSize, src.RasterXSize), 90, np.uint8))
    ds = None
    with pytest.raises(EstimationError, match=r"only \d+ of \d+ matches survived"):
        register(str(blank), [test_scene["pointcloud"]], str(tmp_path / "run"))
    assert not (tmp_path / "run" / FILES["transform"]).exists()
