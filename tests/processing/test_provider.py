"""The provider and every algorithm follow Processing's conventions (in a real QGIS)."""
import re

import pytest
from qgis.core import QgsApplication


def test_provider_is_registered_once(semreg_provider):
    from semantic_registration.plugin import SemregPlugin

    plugin = SemregPlugin(None)
    plugin.initProcessing()   # already registered by the fixture: must not add a second one
    ids = [p.id() for p in QgsApplication.processingRegistry().providers()]
    assert ids.count("semreg") == 1 and plugin.provider is None
    assert semreg_provider.name() == "Semantic registration"


def test_every_algorithm_is_documented(semreg_provider):
    from semantic_registration.processing.base import SemregAlgorithm

    algs = [a for a in semreg_provider.algorithms() if isinstance(a, SemregAlgorithm)]
    assert len(algs) == 11, [a.id() for a in algs]
    for alg in algs:
        assert re.fullmatch(r"[a-z]+", alg.name()), alg.name()
        assert alg.id() == f"semreg:{alg.name()}"
        assert alg.shortHelpString() and alg.displayName() and alg.group()
        assert alg.createInstance() is not alg
        undocumented = [p.name() for p in alg.parameterDefinitions() if not p.help()]
        assert undocumented == [], f"{alg.id()} parameters without help: {undocumented}"


def test_synthetic_scene_runs_in_processing(semreg_provider, tmp_path):
    import processing
    from qgis.core import QgsRasterLayer, QgsVectorLayer

    result = processing.run("semreg:syntheticscene",
                            {"SEED": 2, "LENGTH": 30, "CELL_SIZE": 0.05, "DENSITY": 150,
                             "N_CONTROL": 12, "OUTPUT_FOLDER": str(tmp_path)})

    ortho = QgsRasterLayer(result["ORTHO"], "ortho")
    assert ortho.isValid() and ortho.bandCount() == 3 and ortho.crs().authid() == "EPSG:3826"
    assert ortho.rasterUnitsPerPixelX() == pytest.approx(0.05)
    cps = QgsVectorLayer(result["CONTROL_POINTS"], "cp")
    assert cps.featureCount() == 12
    assert [f.name() for f in cps.fields()][1:] == ["gcp_id", "src_x", "src_y", "dst_x", "dst_y",
                                                    "enabled", "role", "origin"]


def test_modeler_model_chains_the_stages(semreg_provider):
    model = semreg_provider.algorithm("registerchain")
    assert model is not None, "processing/models/register_chain.model3 did not load"
    children = {c.algorithmId() for c in model.childAlgorithms().values()}
    assert children == {"semreg:rasterizepointcloud", "semreg:segmentmarkings",
                        "semreg:matchfeatures", "semreg:filtermatches",
                        "semreg:estimatetransform"}
    names = {p.name() for p in model.parameterDefinitions()}
    assert {"ortho", "pointclouds"} <= names
