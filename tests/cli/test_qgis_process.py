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


def test_bad_parameter_exits_non_zero(qgis_process, tmp_path):
    code, _, _, _ = qgis_process("run", "semreg:syntheticscene", "--", "LENGTH=1",
                                 f"OUTPUT_FOLDER={tmp_path / 'x'}")
    assert code != 0
    assert not (tmp_path / "x" / "ortho.tif").exists()
