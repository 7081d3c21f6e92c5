"""The real qgis_process, as batch users call it (through scripts/semreg-process)."""
import json


def test_list_shows_the_semreg_provider(qgis_process):
    code, doc, out, err = qgis_process("--json", "list")
    assert code == 0, err
    algs = doc["providers"]["semreg"]["algorithms"]
    assert "semreg:syntheticscene" in algs


def test_synthetic_scene_through_qgis_process(qgis_process, tmp_path):
    folder = tmp_path / "scene"
    code, doc, out, err = qgis_process(
        "--json", "run", "semreg:syntheticscene", "--", "SEED=5", "LENGTH=30", "CELL_SIZE=0.05",
        "DENSITY=150", f"OUTPUT_FOLDER={folder}")
    assert code == 0, err
    results = doc["results"]
    truth = json.loads((folder / "truth_transform.json").read_text())
    assert results["TRUTH"] == str(folder / "truth_transform.json")
    assert truth["seed"] == 5 and truth["crs"] == "EPSG:3826"
    for key in ("ORTHO", "POINTCLOUD", "MARKINGS", "CONTROL_POINTS", "POINTS_FILE"):
        assert (folder / results[key].split("/")[-1]).stat().st_size > 0


def test_segment_with_the_shipped_network_through_qgis_process(qgis_process, test_scene,
                                                               tmp_path):
    code, doc, _, err = qgis_process(
        "--json", "run", "semreg:segmentmarkings", "--", f"INPUT={test_scene['ortho']}",
        "METHOD=2", f"OUTPUT={tmp_path / 'sem.tif'}", f"POLYGONS={tmp_path / 'm.gpkg'}")
    assert code == 0, err
    counts = json.loads(doc["results"]["CLASS_COUNTS"])
    assert counts.get("pedestrian_crossing", 0) >= 3
    assert sum(counts.values()) == doc["results"]["N_MARKINGS"]


def test_register_on_the_shipped_networks_markings(qgis_process, test_scene, tmp_path):
    """SEGMENTATION=2: both sensors' markings from the network, the rest of the chain as is;
    against the truth as tests/core/test_pipeline.py checks the classical run."""
    from pathlib import Path

    from semantic_registration.core.synthetic.evaluate import run_errors

    folder = tmp_path / "run"
    code, doc, _, err = qgis_process(
        "--json", "run", "semreg:register", "--", f"ORTHO={test_scene['ortho']}",
        f"POINTCLOUDS={test_scene['pointcloud']}", f"CONTROL_POINTS={test_scene['control_points']}",
        "SEGMENTATION=2", f"OUTPUT_FOLDER={folder}")
    assert code == 0, err
    assert doc["results"]["VERDICT"] == "ok"
    manifest = json.loads((folder / "run_manifest.json").read_text())
    assert manifest["stages"]["segment_ortho"]["method"] == "learned"
    errors = run_errors(Path(test_scene["ortho"]).parent, folder)
    assert errors["check"]["rmse_2d"] < 0.03 and errors["transform_max"] < 0.08


def test_bad_parameter_exits_non_zero(qgis_process, tmp_path):
    code, _, _, _ = qgis_process("run", "semreg:syntheticscene", "--", "LENGTH=1",
                                 f"OUTPUT_FOLDER={tmp_path / 'x'}")
    assert code != 0
    assert not (tmp_path / "x" / "ortho.tif").exists()


def test_rasterize_real_data_through_qgis_process(qgis_process, realdata, tmp_path):
    """The six IGN tiles on the grid of the IGN ortho, as a batch user would run it."""
    from osgeo import gdal

    tiles = sorted((realdata / "laz").glob("*.laz"))
    ortho = realdata / "test_data_rgb.tif"
    args = [f"POINTCLOUDS={t}" for t in tiles]
    code, doc, out, err = qgis_process(
        "--json", "run", "semreg:rasterizepointcloud", "--", *args, f"REFERENCE={ortho}",
        "GROUND=1", f"OUTPUT={tmp_path / 'ign.tif'}")
    assert code == 0, err
    res, ref = gdal.Open(doc["results"]["OUTPUT"]), gdal.Open(str(ortho))
    g, r = res.GetGeoTransform(), ref.GetGeoTransform()
    assert g[1] == r[1] and g[5] == r[5]
    for offset in ((g[0] - r[0]) / r[1], (g[3] - r[3]) / r[5]):  # whole pixels apart
        assert abs(offset - round(offset)) < 1e-6
    assert doc["results"]["GROUND_POINTS"] > 10_000


def test_register_through_qgis_process(qgis_process, test_scene, tmp_path):
    """The batch user's job: one command, every product in the folder, a usable transform."""
    from semantic_registration.core.transform import read_transform_json

    folder = tmp_path / "run"
    code, doc, out, err = qgis_process(
        "--json", "run", "semreg:register", "--", f"ORTHO={test_scene['ortho']}",
        f"POINTCLOUDS={test_scene['pointcloud']}", f"CONTROL_POINTS={test_scene['control_points']}",
        f"OUTPUT_FOLDER={folder}")
    assert code == 0, err
    results = doc["results"]
    transform, crs, written = read_transform_json(results["TRANSFORM"])
    assert crs == "EPSG:3826" and results["N_KEPT"] >= 6
    assert results["VERDICT"] == written["verification"]["verdict"] == "ok"
    manifest = json.loads((folder / "run_manifest.json").read_text())
    assert manifest["stages"]["filter"]["kept"] == results["N_KEPT"]
    assert (folder / "report.html").read_text().count("<svg") == 2
    # the stage algorithm redoes the run's estimate and refinement from the run's files
    code, doc, _, err = qgis_process(
        "--json", "run", "semreg:estimatetransform", "--", f"INPUT={folder / 'matches_kept.gpkg'}",
        f"REFERENCE_SEMANTIC={folder / 'ortho_semantic.tif'}",
        f"TARGET_SEMANTIC={folder / 'intensity_semantic.tif'}",
        f"TARGET={folder / 'intensity.tif'}", f"TRANSFORM={tmp_path / 'again.json'}")
    assert code == 0, err
    assert doc["results"]["REFINE_WINDOWS"] == manifest["stages"]["refine"]["aligned"] >= 6
    assert doc["results"]["VERDICT"] == "ok"
    again = read_transform_json(tmp_path / "again.json")[0]
    assert all(abs(getattr(again, k) - getattr(transform, k)) < 1e-9 for k in "abcd")
    assert abs(again.e - transform.e) < 1e-6 and abs(again.f - transform.f) < 1e-6


def test_a_refused_registration_exits_non_zero_with_its_reason(qgis_process, test_scene,
                                                              tmp_path):
    """A prior that excludes the truth (the scene is shifted by more than 0.5 m): the run
    must refuse, with a reason, and leave no transform.json behind."""
    folder = tmp_path / "run"
    code, _, _, err = qgis_process(
        "--json", "run", "semreg:register", "--", f"ORTHO={test_scene['ortho']}",
        f"POINTCLOUDS={test_scene['pointcloud']}", "MAX_OFFSET=0.2", "MAX_ROTATION=0",
        f"OUTPUT_FOLDER={folder}")
    assert code != 0
    assert "not accepted" in err or "matches survived" in err
    assert not (folder / "transform.json").exists()
