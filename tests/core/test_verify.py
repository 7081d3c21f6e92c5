"""The whole-overlap alignment and the verification: right transforms pass, a lock onto a
repeated pattern or a wrong rotation fails, a pattern that only repeats is not trusted.

The semantic rasters are the scene's truth markings burnt on each grid (tests/core/
match_scenes.py), so these tests measure alignment and verification apart from segmentation.
"""
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import box

from semantic_registration.core.errors import RefusedError
from semantic_registration.core.match.overlap import align_overlap
from semantic_registration.core.matches import Matches
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.core.transform import Affine
from semantic_registration.core.estimate import fit_transform
from semantic_registration.core.match.refine import alignment_fit, refine_fit, rival_refiner
from semantic_registration.core.decide import decide
from semantic_registration.core.verify import (DECISIVE, FAILED, OK, RIVAL_SHARE, _judge,
                                               _only, require_accepted, verify)
from semantic_registration.core.vector_io import write_layer
from semantic_registration.tests.core.match_scenes import burn_markings, make_pair


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """A 40 m test scene turned by 12° and shifted by about 2 m."""
    return make_pair(str(tmp_path_factory.mktemp("pair")),
                     SceneParams.test(seed=3, rotation_deg=12.0, shift=(1.6, -1.2)))


@pytest.fixture(scope="module")
def alignment(pair):
    return align_overlap(pair["ortho_semantic"], pair["intensity_semantic"],
                         pair["intensity"], max_offset=3.0, max_rotation=30.0)


def _worst(found, truth, pair):
    """Largest distance between two transforms over the target's data."""
    x0, y0, x1, y1 = _data_box(pair)
    gx, gy = np.meshgrid(np.linspace(x0, x1, 11), np.linspace(y0, y1, 11))
    return float(np.hypot(*(np.array(found.apply(gx, gy)) - np.array(truth.apply(gx, gy))))
                 .max())


def _data_box(pair):
    from semantic_registration.core.raster_io import raster_grid
    return raster_grid(pair["intensity"]).bounds


def _matches(transform, pair, n=60, seed=0):
    """Matches spread over the ortho's markings, their target ends put by `transform`."""
    from osgeo import gdal
    ds = gdal.Open(pair["ortho_semantic"])
    classes = ds.ReadAsArray()
    gt = ds.GetGeoTransform()
    rows, cols = np.nonzero(classes)
    pick = np.random.default_rng(seed).choice(len(rows), n, replace=False)
    dst = np.column_stack([gt[0] + (cols[pick] + 0.5) * gt[1], gt[3] + (rows[pick] + 0.5) * gt[5]])
    src = np.column_stack(transform.inverse().apply(*dst.T))
    cls = classes[rows[pick], cols[pick]].astype(int)
    return Matches(src, dst, np.ones(n), cls, cls, ["test"] * n)


def test_the_whole_overlap_finds_rotation_and_shift(pair, alignment):
    truth = pair["truth_affine"]
    assert _worst(alignment.transform, truth, pair) < 0.1
    assert alignment.best.angle == pytest.approx(truth.decompose()["rotation_deg"], abs=0.1)


def test_the_truth_is_verified_ok(pair, alignment):
    truth = pair["truth_affine"]
    v = verify(truth, alignment, _matches(truth, pair))
    assert v["verdict"] == OK, v["reasons"]
    assert v["departure_m"] < v["tolerance_m"] and v["support"]["markings"] >= 2
    assert v["agreement"]["overall"] >= 0.8 * v["best_alignment_agreement"]
    require_accepted(v, accept_doubtful=False)


def test_a_refined_fit_is_verified_on_the_windows_its_refinement_ended_on(pair, alignment):
    """Unambiguous, a transform refined on the windows is verified on the windows of the
    refinement's last round, which are those that align under it: nothing is refined again
    (the windows test, which refines it as it refines each hypothesis, is not needed)."""
    truth = pair["truth_affine"]
    matches = _matches(truth, pair)
    sides = (pair["ortho_semantic"], pair["intensity_semantic"])
    fit, summary, windows = refine_fit(fit_transform(matches.src, matches.dst, "auto"),
                                       matches, *sides, coverage=pair["intensity"],
                                       search=alignment.search)
    done = {}
    rival = rival_refiner(fit, matches, *sides, coverage=pair["intensity"],
                          search=alignment.search, done=done)
    v = verify(fit.transform, alignment, matches, summary, rival, windows=windows)
    assert v["verdict"] == OK and v["windows_test"] is None, v["reasons"]
    assert v["window_support"]["windows"] == summary["aligned"] == len(windows.dst) >= 6
    assert v["window_support"]["markings"] >= 2 and not done
    assert v["areas"]["with_markings"] == summary["with_markings"]


@pytest.mark.parametrize("by_group, as_paint, poor", [(0.2, 0.45, False), (0.45, 0.2, False),
                                                     (0.25, 0.2, True)])
def test_markings_agree_poorly_only_by_group_and_as_paint(pair, alignment, by_group, as_paint,
                                                          poor):
    """The two segmentations may class a marking differently (its group correlates at 0
    while its paint lies on the other sensor's), or one may mark paint the other has not:
    either alone is no doubt, both are."""
    truth = pair["truth_affine"]
    block = verify(truth, alignment, _matches(truth, pair))
    block["agreement"] = {**block["agreement"], "overall": by_group, "all paint": as_paint}
    block["best_alignment_agreement"] = by_group      # the best alignment agrees no better
    failed, doubts = _judge(block)
    assert any("agree poorly" in r for r in doubts) == poor, doubts
    assert not failed


@pytest.mark.parametrize("wrong", [Affine(e=0.9), Affine.similarity(1.0, 1.0)],
                         ids=["one stripe off", "a degree off"])
def test_a_wrong_transform_fails_with_its_reason(pair, alignment, wrong):
    truth = pair["truth_affine"]
    about = np.array(truth.apply(*alignment.search.centre))
    off = Affine(e=about[0], f=about[1]).compose(wrong).compose(
        Affine(e=-about[0], f=-about[1])).compose(truth)
    v = verify(off, alignment, _matches(off, pair))
    assert v["verdict"] == FAILED
    assert any("departs" in r for r in v["reasons"])
    with pytest.raises(RefusedError, match="verification failed.*departs"):
        require_accepted(v, accept_doubtful=True)


def test_without_markings_to_compare_the_verdict_is_doubtful(pair):
    truth = pair["truth_affine"]
    v = verify(truth, None, _matches(truth, pair))
    assert v["verdict"] == "doubtful" and "not verified" in v["reasons"][0]
    with pytest.raises(RefusedError, match="ACCEPT_DOUBTFUL"):
        require_accepted(v, accept_doubtful=False)
    require_accepted(v, accept_doubtful=True)


def test_a_pattern_that_only_repeats_is_not_trusted(pair, tmp_path):
    """Stripes alone, 0.5 m wide every 1 m, in both rasters: a shift by one period explains
    them as well as the truth does."""
    truth = pair["truth_affine"]
    x0, y0, x1, y1 = _data_box(pair)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    stripes = [box(cx - 6 + i, cy - 2, cx - 5.5 + i, cy + 2) for i in range(12)]
    markings = str(tmp_path / "stripes.gpkg")
    write_layer(markings, "markings", "Polygon", [("class_id", int)],
                [(s, {"class_id": 5}) for s in stripes], "")
    ref, tgt = str(tmp_path / "ref.tif"), str(tmp_path / "tgt.tif")
    burn_markings(markings, pair["ortho"], ref)
    burn_markings(markings, pair["intensity"], tgt, moved_by=truth.inverse(), only_data=True)
    found = align_overlap(ref, tgt, pair["intensity"], max_offset=3.0, max_rotation=30.0)
    matches = _matches(truth, pair)
    v = verify(truth, found, matches)
    assert v["verdict"] in ("doubtful", "failed")
    assert v["ambiguity"]["ratio"] > 0.85 and "repeat" in " ".join(v["reasons"])
    # refined on the windows, the period-off alternative aligns the stripes' windows as well:
    # the windows cannot tell the repeats apart either
    fit, summary, _ = refine_fit(fit_transform(matches.src, matches.dst, "auto"), matches,
                                 ref, tgt, coverage=pair["intensity"], search=found.search)
    rival = rival_refiner(fit, matches, ref, tgt, coverage=pair["intensity"],
                          search=found.search)
    v = verify(fit.transform, found, matches, summary, rival)
    assert v["verdict"] in ("doubtful", "failed")
    assert v["ambiguity"]["windows"]["verdict"] != "resolved"


def test_a_hypothesis_off_aligns_few_windows_of_its_own(pair, alignment):
    """What lets the verification resolve an ambiguity: refined the same way, a hypothesis
    a stripe off walks back onto the truth (then it proves nothing), and one farther off
    aligns far fewer windows the truth does not than the truth aligns that it does not."""
    truth = pair["truth_affine"]
    matches = _matches(truth, pair)
    fit = fit_transform(matches.src, matches.dst, "auto")
    rival = rival_refiner(fit, matches, pair["ortho_semantic"], pair["intensity_semantic"],
                          coverage=pair["intensity"], search=alignment.search)
    right, _ = rival(truth)
    _, back = rival(Affine(e=0.9).compose(truth))
    assert _worst(back, truth, pair) < alignment.search.tolerance
    far, stayed = rival(Affine(e=1.7, f=0.6).compose(truth))
    assert _worst(stayed, truth, pair) > 0.5
    assert _only(right, far) >= 6 and _only(far, right) <= RIVAL_SHARE * _only(right, far)


def test_both_verifications_of_a_run_refine_each_hypothesis_once(pair, alignment):
    """When the matches' transform is not accepted the alignment's is verified too, and both
    weigh the search's hypotheses: a hypothesis is refined once for both (decide shares the
    refinements), which is right because the refinement depends on the hypothesis and the
    model alone, not on the fit a Rival was made from; another model refines it anew."""
    truth = pair["truth_affine"]
    matches = _matches(truth, pair)
    sides = (pair["ortho_semantic"], pair["intensity_semantic"])
    kw = dict(coverage=pair["intensity"], search=alignment.search)
    start = alignment_fit(alignment, matches, "auto")
    other_fit = replace(start, transform=Affine(e=0.3).compose(truth))
    done = {}
    hypothesis = Affine(e=0.9).compose(truth)
    refined = rival_refiner(start, matches, *sides, **kw, done=done)(hypothesis)
    assert rival_refiner(other_fit, matches, *sides, **kw, done=done)(hypothesis) is refined
    alone = rival_refiner(other_fit, matches, *sides, **kw)(hypothesis)
    assert alone[1] == refined[1]
    assert len(alone[0].dst) == len(refined[0].dst) > 0
    rival_refiner(alignment_fit(alignment, matches, "affine"), matches, *sides, **kw,
                  done=done)(hypothesis)
    assert len(done) == 2


def test_a_transform_off_at_one_end_shows_displaced_paint(pair, alignment):
    """Turned by 0.3° about the data's west edge, a transform stays within a few cells of
    the truth over half the area and is about 25 cm off at the far edge: fewer windows show
    the same paint displaced than aligned, but a third of them do; under the truth none."""
    truth = pair["truth_affine"]
    x0, y0, _, y1 = _data_box(pair)
    west = truth.apply(x0, (y0 + y1) / 2)
    off = Affine.similarity(1.0, 0.3, about=west).compose(truth)
    matches = _matches(truth, pair)
    fit = fit_transform(matches.src, matches.dst, "auto")
    rival = rival_refiner(fit, matches, pair["ortho_semantic"], pair["intensity_semantic"],
                          coverage=pair["intensity"], search=alignment.search)
    for transform, displaced in ((truth, False), (off, True)):
        v = verify(transform, alignment, _matches(transform, pair), rival=rival)
        assert any("displaced" in r for r in v["reasons"]) == displaced, v["reasons"]
    assert v["verdict"] != OK and v["areas"]["displaced"] < v["areas"]["aligned"], v["areas"]


def test_too_little_paint_is_refused_naming_the_side(pair, tmp_path):
    empty = str(tmp_path / "empty.gpkg")
    write_layer(empty, "markings", "Polygon", [("class_id", int)], [], "")
    blank = str(tmp_path / "blank.tif")
    burn_markings(empty, pair["intensity"], blank)
    with pytest.raises(RefusedError, match=r"target semantic raster .*blank.tif marks 0.0 m²"):
        align_overlap(pair["ortho_semantic"], blank, pair["intensity"])


def _no_matches():
    none = np.zeros((0, 2))
    return Matches(none, none, np.zeros(0), np.zeros(0, int), np.zeros(0, int), [])


def test_without_matches_the_alignment_registers_and_is_verified(pair, alignment):
    """No match survived (the two sensors' markings differ in detail): the whole-overlap
    alignment, refined on the windows and set apart from the search's other hypotheses by
    them, stands, and the products list the windows it stands on."""
    truth = pair["truth_affine"]
    decision = decide(_no_matches(), alignment, (pair["ortho_semantic"],
                                                 pair["intensity_semantic"]),
                      model="auto", coverage=pair["intensity"],
                      too_few=RefusedError("only 0 of 0 matches survived filtering"))
    v = decision.verification
    assert v["source"] == "alignment" and v["verdict"] == OK, v["reasons"]
    assert v["windows_test"]["verdict"] in DECISIVE
    assert v["window_support"]["markings"] >= 2
    # within two cells over all the data (the burnt pair's target edges sit half a cell off
    # under rotation, 2 cm here; bench_robustness measures accuracy on rendered scenes)
    assert _worst(decision.fit.transform, truth, pair) < 0.08
    assert len(decision.pairs) == v["window_support"]["windows"] >= 6
    assert decision.fit.residuals.shape == (len(decision.pairs), 2)


def test_without_matches_and_without_markings_that_hold_the_refusal_stands(pair, alignment,
                                                                          tmp_path):
    """The alignment is tried only where the windows refine it; else the matches' refusal
    is what the user reads, with the windows' reason added."""
    empty = str(tmp_path / "none.gpkg")
    write_layer(empty, "markings", "Polygon", [("class_id", int)], [], "")
    blank = str(tmp_path / "blank.tif")
    burn_markings(empty, pair["intensity"], blank)
    with pytest.raises(RefusedError, match="only 0 of 0 matches.*Nor does the alignment"):
        decide(_no_matches(), alignment, (pair["ortho_semantic"], blank), model="auto",
               coverage=pair["intensity"], too_few=RefusedError("only 0 of 0 matches"))


@pytest.mark.parametrize("past", [True, False], ids=["truth past the prior", "inside it"])
def test_a_best_at_the_prior_edge_is_searched_past(pair, alignment, past):
    """A prior a little too small cuts the truth off: the search looks past its edge, and the
    verification says the point cloud is off by more than MAX_OFFSET; a truth just inside
    the prior raises no doubt."""
    truth = pair["truth_affine"]
    centre = np.array(alignment.search.centre)
    offset = float(np.hypot(*(np.ravel(truth.apply(*centre)) - centre)))
    prior = offset - 0.1 if past else offset + 0.05
    found = align_overlap(pair["ortho_semantic"], pair["intensity_semantic"],
                          pair["intensity"], max_offset=prior, max_rotation=30.0)
    assert found.prior == prior
    assert _worst(found.transform, truth, pair) < 0.1
    v = verify(truth, found, _matches(truth, pair))
    if past:
        said = v["prior_edge"]
        assert said.startswith("a shift of") and said.endswith(f"for {prior:g} m")
        assert float(said.split()[3]) == pytest.approx(offset, abs=0.05)
        assert v["verdict"] != OK and any("MAX_OFFSET" in r for r in v["reasons"])
    else:
        assert v["prior_edge"] == "" and v["verdict"] == OK, v["reasons"]
