"""semreg:matchfeatures through Processing: parameters → engine → styled match layer."""
import json

import pytest
from qgis.core import QgsProcessingException, QgsVectorLayer

from semantic_registration.core.matches import read_matches
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.tests.core.match_scenes import errors, make_pair


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return make_pair(str(tmp_path_factory.mktemp("pair")), SceneParams.test(seed=3))


def _run(params):
    import processing

    return processing.run("semreg:matchfeatures", params)


def test_match_features_writes_the_match_layer(semreg_provider, pair, tmp_path):
    out = _run({"REFERENCE": pair["ortho"], "TARGET": pair["intensity"],
                "REFERENCE_SEMANTIC": pair["ortho_semantic"],
                "TARGET_SEMANTIC": pair["intensity_semantic"], "MAX_ROTATION": 10,
                "OUTPUT": str(tmp_path / "matches.gpkg")})
    layer = QgsVectorLayer(out["OUTPUT"], "m")
    assert layer.isValid() and layer.featureCount() == out["N_MATCHES"] >= 300
    assert {"src_x", "dst_y", "score", "src_class", "dst_class", "method"} <= \
        set(layer.fields().names())
    assert layer.crs().authid() == "EPSG:3826"
    assert out["WINDOWS"] == 2 and out["WINDOWS_SKIPPED"] == 0
    truth = pair["truth_affine"]
    assert out["ROTATION_DEG"] == pytest.approx(truth.decompose()["rotation_deg"], abs=0.3)
    matches, _ = read_matches(out["OUTPUT"])
    assert (errors(matches, truth) <= 0.1).mean() >= 0.8
    assert json.loads(out["SUMMARY"])["method"] == "xfeat_lighterglue"


def test_match_features_on_original_rasters_with_sift(semreg_provider, pair, tmp_path):
    out = _run({"REFERENCE": pair["ortho"], "TARGET": pair["intensity"], "METHOD": 2,
                "MATCH_ON": 1, "OUTPUT": str(tmp_path / "sift.gpkg")})
    assert json.loads(out["SUMMARY"])["match_on"] == "original"
    assert QgsVectorLayer(out["OUTPUT"], "m").featureCount() == out["N_MATCHES"]


def test_semantic_matching_without_semantic_rasters_fails_clearly(semreg_provider, pair,
                                                                  tmp_path):
    with pytest.raises(QgsProcessingException, match="semreg:segmentmarkings"):
        _run({"REFERENCE": pair["ortho"], "TARGET": pair["intensity"],
              "OUTPUT": str(tmp_path / "m.gpkg")})
