"""semreg:estimatetransform verifies what it fits: a pattern that only repeats is refused with
its reason and no transform file, or kept as doubtful only when the user accepts it."""
from pathlib import Path

import numpy as np
import pytest
from qgis.core import QgsProcessingException
from shapely.geometry import box

from semantic_registration.core.matches import Matches, write_matches
from semantic_registration.core.raster_io import raster_grid
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.core.vector_io import write_layer
from semantic_registration.tests.core.match_scenes import burn_markings, make_pair


@pytest.fixture(scope="module")
def stripes(tmp_path_factory):
    """A test scene whose semantic rasters hold twelve crossing stripes and nothing else,
    and matches on them that follow the truth."""
    folder = tmp_path_factory.mktemp("stripes")
    pair = make_pair(str(folder), SceneParams.test(seed=3))
    truth = pair["truth_affine"]
    x0, y0, x1, y1 = raster_grid(pair["intensity"]).bounds
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    markings = str(folder / "stripes.gpkg")
    write_layer(markings, "markings", "Polygon", [("class_id", int)],
                [(box(cx - 6 + i, cy - 2, cx - 5.5 + i, cy + 2), {"class_id": 5})
                 for i in range(12)], "")
    paths = {"ref": str(folder / "ref.tif"), "tgt": str(folder / "tgt.tif"),
             "intensity": pair["intensity"], "matches": str(folder / "matches.gpkg")}
    burn_markings(markings, pair["ortho"], paths["ref"])
    burn_markings(markings, pair["intensity"], paths["tgt"], moved_by=truth.inverse(),
                  only_data=True)
    rng = np.random.default_rng(0)
    dst = np.column_stack([cx + rng.uniform(-6, 6, 40), cy + rng.uniform(-2, 2, 40)])
    src = np.column_stack(truth.inverse().apply(*dst.T))
    five = np.full(40, 5)
    write_matches(paths["matches"], Matches(src, dst, np.ones(40), five, five, ["t"] * 40),
                  raster_grid(pair["ortho"]).crs_wkt)
    return paths


def _estimate(stripes, out, **extra):
    import processing

    return processing.run("semreg:estimatetransform", {
        "INPUT": stripes["matches"], "REFERENCE_SEMANTIC": stripes["ref"],
        "TARGET_SEMANTIC": stripes["tgt"], "TARGET": stripes["intensity"],
        "TRANSFORM": str(out), **extra})


def test_a_repeating_pattern_is_refused_and_writes_nothing(semreg_provider, stripes, tmp_path):
    out = tmp_path / "t.json"
    with pytest.raises(QgsProcessingException, match="not accepted: verification "
                                                     "(doubtful|failed).*repeat"):
        _estimate(stripes, out)
    assert not out.exists()


def test_accepting_doubt_keeps_a_doubtful_transform_but_never_a_failed_one(semreg_provider,
                                                                           stripes, tmp_path):
    out = tmp_path / "t.json"
    try:
        result = _estimate(stripes, out, ACCEPT_DOUBTFUL=True)
    except QgsProcessingException as exc:
        assert "verification failed" in str(exc) and not out.exists()
        return
    assert result["VERDICT"] == "doubtful" and Path(result["TRANSFORM"]).exists()


def test_with_too_few_matches_the_alignment_stands_in(semreg_provider, tmp_path):
    """Three matches cannot fit a transform worth refining: with the semantic rasters, the
    whole-overlap alignment refined on the windows is verified in their place, and the
    products list the windows it stands on."""
    import json

    import processing

    pair = make_pair(str(tmp_path / "pair"), SceneParams.test(seed=3))
    truth = pair["truth_affine"]
    dst = np.array([[250010.0, 2650020.0], [250020.0, 2650030.0], [250030.0, 2650040.0]])
    src = np.column_stack(truth.inverse().apply(*dst.T))
    matches = str(tmp_path / "three.gpkg")
    write_matches(matches, Matches(src, dst, np.ones(3), np.zeros(3, int), np.zeros(3, int),
                                   ["t"] * 3), raster_grid(pair["ortho"]).crs_wkt)
    out = tmp_path / "t.json"
    result = processing.run("semreg:estimatetransform", {
        "INPUT": matches, "REFERENCE_SEMANTIC": pair["ortho_semantic"],
        "TARGET_SEMANTIC": pair["intensity_semantic"], "TARGET": pair["intensity"],
        "TRANSFORM": str(out), "RESIDUALS": str(tmp_path / "residuals.gpkg")})
    doc = json.loads(out.read_text())
    assert result["VERDICT"] == "ok" and doc["verification"]["source"] == "alignment"
    assert result["N_MATCHES"] == doc["residuals"]["n"] == \
        doc["verification"]["window_support"]["windows"] >= 6
    x0, y0, x1, y1 = raster_grid(pair["intensity"]).bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, 9), np.linspace(y0, y1, 9))
    from semantic_registration.core.transform import read_transform_json
    found = read_transform_json(str(out))[0]
    assert np.hypot(*(np.array(found.apply(gx, gy)) - np.array(truth.apply(gx, gy)))).max() < 0.08
