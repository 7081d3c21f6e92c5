"""semreg:segmentmarkings and semreg:exporttrainingtiles through Processing."""
import json
from pathlib import Path

import pytest
from qgis.core import QgsProcessingException, QgsRasterLayer, QgsVectorLayer

MODEL = str(Path(__file__).resolve().parents[1] / "data" / "tiny_yoloseg.onnx")


def _run(alg, params):
    import processing

    return processing.run(f"semreg:{alg}", params)


def test_segment_markings_classical(semreg_provider, test_scene, tmp_path):
    out = _run("segmentmarkings", {"INPUT": test_scene["ortho"],
                                   "OUTPUT": str(tmp_path / "sem.tif"),
                                   "POLYGONS": str(tmp_path / "markings.gpkg")})
    sem = QgsRasterLayer(out["OUTPUT"], "sem")
    ortho = QgsRasterLayer(test_scene["ortho"], "ortho")
    assert sem.isValid() and sem.bandCount() == 1 and sem.extent() == ortho.extent()
    assert sem.crs().authid() == "EPSG:3826" and out["SENSOR_USED"] == "ortho"
    polygons = QgsVectorLayer(out["POLYGONS"], "m")
    assert polygons.featureCount() == out["N_MARKINGS"] > 10
    assert [f.name() for f in polygons.fields()][1:] == ["class_id", "class_name", "score",
                                                         "area"]
    counts = json.loads(out["CLASS_COUNTS"])
    assert counts["pedestrian_crossing"] >= 3 and sum(counts.values()) == out["N_MARKINGS"]


def test_segment_markings_onnx_and_its_errors(semreg_provider, test_scene, tmp_path):
    cmap = tmp_path / "map.json"
    cmap.write_text(json.dumps({"zebra": "pedestrian_crossing", "stop": "stop_line",
                                "other": None}))
    out = _run("segmentmarkings", {"INPUT": test_scene["ortho"], "METHOD": 1, "MODEL": MODEL,
                                   "CLASS_MAP": str(cmap), "CONF": 0.5,
                                   "OUTPUT": str(tmp_path / "sem.tif"),
                                   "POLYGONS": str(tmp_path / "m.gpkg")})
    assert set(json.loads(out["CLASS_COUNTS"])) <= {"pedestrian_crossing", "stop_line"}
    with pytest.raises(QgsProcessingException, match="none of its labels"):
        _run("segmentmarkings", {"INPUT": test_scene["ortho"], "METHOD": 1, "MODEL": MODEL,
                                 "OUTPUT": str(tmp_path / "b.tif"),
                                 "POLYGONS": str(tmp_path / "b.gpkg")})


def test_export_training_tiles(semreg_provider, test_scene, tmp_path):
    out = _run("exporttrainingtiles", {"INPUT": test_scene["ortho"],
                                       "POLYGONS": test_scene["markings"],
                                       "CLASS_FIELD": "class_name", "TILE": 640,
                                       "OUTPUT_FOLDER": str(tmp_path / "ds")})
    assert out["N_TILES"] == out["N_TRAIN"] + out["N_VAL"] > 0 and out["N_LABELS"] > 50
    assert Path(out["DATASET"]).read_text().startswith("# YOLO segmentation dataset")
    assert len(list((tmp_path / "ds" / "labels").rglob("*.txt"))) == out["N_TILES"]


def test_segment_markings_with_the_shipped_network(semreg_provider, test_scene, tmp_path):
    out = _run("segmentmarkings", {"INPUT": test_scene["ortho"], "METHOD": 2,
                                   "OUTPUT": str(tmp_path / "sem.tif"),
                                   "POLYGONS": str(tmp_path / "markings.gpkg")})
    sem = QgsRasterLayer(out["OUTPUT"], "sem")
    assert sem.isValid() and sem.extent() == QgsRasterLayer(test_scene["ortho"], "o").extent()
    counts = json.loads(out["CLASS_COUNTS"])
    assert counts.get("pedestrian_crossing", 0) >= 3
    assert QgsVectorLayer(out["POLYGONS"], "m").featureCount() == out["N_MARKINGS"]
    with pytest.raises(QgsProcessingException, match="is not a markings network"):
        _run("segmentmarkings", {"INPUT": test_scene["ortho"], "METHOD": 2, "MODEL": MODEL,
                                 "OUTPUT": str(tmp_path / "b.tif"),
                                 "POLYGONS": str(tmp_path / "b.gpkg")})
