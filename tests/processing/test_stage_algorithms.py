"""Stages 4–7 through Processing, chained as a user (or the Modeler) would chain them."""
import json
from pathlib import Path

import laspy
import numpy as np
import pytest
from qgis.core import QgsProcessingException, QgsVectorLayer

from semantic_registration.core.controlpoints import read_gpkg
from semantic_registration.core.matches import Matches, write_matches
from semantic_registration.core.raster_io import crs_wkt
from semantic_registration.core.transform import Affine, read_transform_json

TRUE = Affine.similarity(1.002, 1.2, 0.7, -0.5, about=(250020.0, 2650030.0))


def _run(alg, params):
    import processing

    return processing.run(f"semreg:{alg}", params)


@pytest.fixture
def match_layer(tmp_path):
    rng = np.random.default_rng(7)
    n = 150
    src = np.column_stack([rng.uniform(250000, 250040, n), rng.uniform(2650000, 2650060, n)])
    dst = np.column_stack(TRUE.apply(*src.T)) + rng.normal(0, 0.005, (n, 2))
    dst[:40] += rng.uniform(-2, 2, (40, 2))
    cls = rng.integers(1, 14, n)
    dcls = cls.copy()
    dcls[:10] = cls[:10] % 13 + 1
    path = tmp_path / "matches.gpkg"
    write_matches(path, Matches(src, dst, rng.uniform(0, 1, n), cls, dcls, ["test"] * n),
                  crs_wkt("EPSG:3826"))
    return str(path)


def test_filter_estimate_assess_apply_chain(semreg_provider, match_layer, tmp_path, test_scene):
    f = _run("filtermatches", {"INPUT": match_layer, "THRESHOLD": 0.03,
                               "KEPT": str(tmp_path / "kept.gpkg"),
                               "REJECTED": str(tmp_path / "rejected.gpkg")})
    assert f["N_SEMANTIC"] == 10 and f["N_KEPT"] + f["N_REJECTED"] == 150
    assert f["N_KEPT"] >= 105
    rejected = QgsVectorLayer(f["REJECTED"], "r")
    assert {ft["reason"] for ft in rejected.getFeatures()} <= {"semantic", "ransac"}

    estimate = {"INPUT": f["KEPT"], "TRANSFORM": str(tmp_path / "t.json"),
                "RESIDUALS": str(tmp_path / "res.gpkg"), "POINTS": str(tmp_path / "kept.points")}
    # without semantic rasters nothing can verify the fit: refused unless accepted
    with pytest.raises(QgsProcessingException, match="verification doubtful: not verified.*"
                                                     "ACCEPT_DOUBTFUL"):
        _run("estimatetransform", estimate)
    assert not (tmp_path / "t.json").exists()
    e = _run("estimatetransform", {**estimate, "ACCEPT_DOUBTFUL": True})
    t, crs, doc = read_transform_json(e["TRANSFORM"])
    assert e["VERDICT"] == doc["verification"]["verdict"] == "doubtful"
    probe = np.array(t.apply(250030.0, 2650050.0)) - np.array(TRUE.apply(250030.0, 2650050.0))
    assert np.hypot(*probe) < 0.005 and crs == "EPSG:3826"
    assert doc["residuals"]["rmse_2d"] == pytest.approx(e["RMSE_2D"]) and e["RMSE_2D"] < 0.01
    assert QgsVectorLayer(e["RESIDUALS"], "res").featureCount() == f["N_KEPT"]
    assert len(Path(e["POINTS"]).read_text().splitlines()) == f["N_KEPT"] + 2

    # the scene's truth transform on its own control points: check RMSE ≈ picking noise
    a = _run("assessaccuracy", {"CONTROL_POINTS": test_scene["control_points"],
                                "TRANSFORM": test_scene["truth"],
                                "REPORT": str(tmp_path / "r.html"),
                                "REPORT_JSON": str(tmp_path / "r.json")})
    assert 0 < a["CHECK_RMSE_2D"] < 0.02 and a["CHECK_SHARE_5CM"] == 1.0
    assert json.loads(Path(a["REPORT_JSON"]).read_text())["summary"]["check"]["n"] == a["N_CHECK"]

    out = _run("applytransform", {"INPUTS": [test_scene["pointcloud"]],
                                  "TRANSFORM": test_scene["truth"],
                                  "OUTPUT_FOLDER": str(tmp_path / "reg")})
    reg = laspy.read(out["OUTPUT_FILES"][0])
    orig = laspy.read(test_scene["pointcloud"])
    truth = read_transform_json(test_scene["truth"])[0]
    ex, ey = truth.apply(orig.x, orig.y)
    assert len(reg.points) == len(orig.points) and np.abs(reg.x - ex).max() < 0.002
    assert out["PDAL_MATRIX"].split()[3] == f"{truth.e:.12g}"


def test_assess_fits_when_no_transform_and_gates(semreg_provider, test_scene, tmp_path):
    pts, _ = read_gpkg(test_scene["control_points"])
    a = _run("assessaccuracy", {"CONTROL_POINTS": test_scene["control_points"]})
    assert a["N_CONTROL"] == sum(p.role == "control" for p in pts)
    assert a["CHECK_RMSE_2D"] < 0.03
    with pytest.raises(QgsProcessingException, match="quality gate failed"):
        _run("assessaccuracy", {"CONTROL_POINTS": test_scene["control_points"],
                                "MAX_RMSE": 0.0001})


def test_estimate_refuses_collinear_matches(semreg_provider, tmp_path):
    src = np.column_stack([np.linspace(250000, 250050, 20), np.full(20, 2650000.0)])
    path = tmp_path / "line.gpkg"
    write_matches(path, Matches(src, src + 0.5, np.ones(20), np.ones(20, int),
                                np.ones(20, int), ["t"] * 20), crs_wkt("EPSG:3826"))
    with pytest.raises(QgsProcessingException, match="collinear"):
        _run("estimatetransform", {"INPUT": str(path), "MODEL": 1,  # affine
                                   "TRANSFORM": str(tmp_path / "t.json")})
    assert not (tmp_path / "t.json").exists()
