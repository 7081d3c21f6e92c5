"""Dense refinement: ECC on the semantic images pulls a slightly wrong transform onto the
truth, and declines when it has too little to go on."""
import numpy as np
import pytest

from semantic_registration.core.errors import RefusedError
from semantic_registration.core.estimate import fit_transform
from semantic_registration.core.match.overlap import align_overlap
from semantic_registration.core.match.refine import MIN_WINDOWS, refine_fit, window_pairs
from semantic_registration.core.match.sources import RasterSource
from semantic_registration.core.matches import Matches
from semantic_registration.core.raster_io import raster_grid
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.core.transform import Affine
from semantic_registration.core.verify import require_accepted, verify
from semantic_registration.tests.core.match_scenes import make_pair


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return make_pair(str(tmp_path_factory.mktemp("refine")), SceneParams.test(seed=3))


def _probe(p, raster="ortho"):
    x0, y0, x1, y1 = raster_grid(p[raster]).bounds
    return np.meshgrid(np.linspace(x0, x1, 7), np.linspace(y0, y1, 7))


def _error(t, truth, probe):
    return np.hypot(*(np.array(t.apply(*probe)) - np.array(truth.apply(*probe)))).max()


def _matches_of(t, p, n=50, seed=0):
    """Matches that follow the transform `t` exactly (as keypoints leaning on it do)."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = raster_grid(p["intensity"]).bounds
    src = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
    dst = np.column_stack(t.apply(src[:, 0], src[:, 1]))
    ones = np.ones(n, int)
    return Matches(src, dst, np.ones(n), ones, ones, ["test"] * n)


def test_windows_without_paint_are_passed_over_and_nothing_else(pair):
    args = (pair["ortho_semantic"], pair["intensity_semantic"], pair["truth_affine"])
    looked = window_pairs(*args)
    every = window_pairs(*args, visit=range(looked.summary["windows"]))
    assert 0 < looked.summary["with_markings"] < looked.summary["windows"]
    assert looked.marked == every.marked and looked.summary == every.summary
    assert np.array_equal(looked.src, every.src) and np.array_equal(looked.dst, every.dst)


def test_marked_blocks_read_in_strips_are_those_of_the_whole_raster(pair):
    source = RasterSource(pair["ortho_semantic"], "reference semantic", "classes")
    whole, grid = source.marked_blocks(block=8)
    strips, _ = source.marked_blocks(block=8, strip_pixels=8 * source.grid.width * 3)
    classes = source.ds.GetRasterBand(1).ReadAsArray() > 0
    rows, cols = np.nonzero(classes)
    expected = np.zeros_like(whole)
    expected[rows // 8, cols // 8] = True
    assert whole.any() and np.array_equal(whole, expected) and np.array_equal(strips, whole)
    assert (grid.width, grid.dx) == (-(-source.grid.width // 8), source.grid.dx * 8)


def test_a_slightly_wrong_fit_is_pulled_onto_the_truth(pair):
    truth, probe = pair["truth_affine"], _probe(pair)
    centre = [float(np.mean(v)) for v in probe]
    wrong = Affine.similarity(1.001, 0.05, 0.03, -0.02, about=centre).compose(truth)
    matches = _matches_of(wrong, pair)
    fit = fit_transform(matches.src, matches.dst, "auto")
    refined, summary, _ = refine_fit(fit, matches, pair["ortho_semantic"],
                                     pair["intensity_semantic"])
    assert summary["applied"] and summary["aligned"] >= MIN_WINDOWS
    # `auto`: the windows' affine, drawn towards the similarity; the matches' choice is kept
    assert refined.model == "affine" and "refined" in refined.selection
    assert refined.selection["chosen"] == fit.selection["chosen"]
    before, after = _error(fit.transform, truth, probe), _error(refined.transform, truth, probe)
    assert before > 0.04 and after < 0.5 * before
    # residuals still describe the matches, under the refined transform
    expected = np.column_stack(refined.transform.apply(*matches.src.T)) - matches.dst
    assert refined.residuals == pytest.approx(expected)


def test_correspondences_sit_on_the_truth(pair):
    truth = pair["truth_affine"]
    pairs = window_pairs(pair["ortho_semantic"], pair["intensity_semantic"], truth)
    src, dst, info, summary = pairs.src, pairs.dst, pairs.information, pairs.summary
    assert summary["aligned"] == len(src) == len(info) >= MIN_WINDOWS
    error = np.column_stack(truth.apply(*src.T)) - dst
    # sub-pixel in the directions each window fixes (a line's along-shift is free); markings
    # cut off where the drive's coverage ends pull a window by up to about half a cell
    fixed = np.sqrt(np.einsum("ni,nij,nj->n", error, info, error))
    assert np.median(fixed) < 0.5 * summary["cell_size"]
    assert np.trace(info, axis1=1, axis2=2) == pytest.approx(np.ones(len(info)))


def test_an_affine_truth_is_found_not_its_similarity(tmp_path):
    # shear and two scales as a real affine error has them: a similarity misses by centimetres
    params = SceneParams.test(seed=5, randomize=True, layout="four_way",
                              scale_xy=(1.0012, 0.9992), shear=0.0015)
    p = make_pair(str(tmp_path), params)
    truth, probe = p["truth_affine"], _probe(p, "intensity")   # where the drive is
    matches = _matches_of(Affine(e=0.02, f=-0.01).compose(truth), p)
    similar = fit_transform(matches.src, matches.dst, "similarity")
    fit = fit_transform(matches.src, matches.dst, "auto")
    refined, summary, _ = refine_fit(fit, matches, p["ortho_semantic"], p["intensity_semantic"])
    assert summary["applied"]
    assert _error(refined.transform, truth, probe) < 0.5 * _error(similar.transform, truth, probe)


def test_a_wrong_fit_is_flagged_then_refused(pair):
    far = Affine(e=2.0)   # 2 m off, inside the prior: no window's shift is believable
    truth = pair["truth_affine"]
    matches = _matches_of(far.compose(truth), pair)
    fit = fit_transform(matches.src, matches.dst, "similarity")
    refined, summary, _ = refine_fit(fit, matches, pair["ortho_semantic"],
                                     pair["intensity_semantic"])
    assert refined.transform == fit.transform and not summary["applied"]
    assert "kept" in summary["note"] and summary["with_markings"] >= MIN_WINDOWS
    assert any("do not meet under the fitted transform" in w for w in refined.warnings)
    # the refinement only warns; the verification refuses it
    alignment = align_overlap(pair["ortho_semantic"], pair["intensity_semantic"],
                              pair["intensity"])
    verification = verify(refined.transform, alignment, matches, summary)
    assert verification["verdict"] == "failed"
    with pytest.raises(RefusedError, match="departs by 2.0"):
        require_accepted(verification, accept_doubtful=True)


def test_too_few_marked_windows_keep_the_fit_quietly(pair):
    truth = pair["truth_affine"]
    matches = _matches_of(truth, pair)
    fit = fit_transform(matches.src, matches.dst, "similarity")
    refined, summary, _ = refine_fit(fit, matches, pair["ortho_semantic"],
                                     pair["intensity_semantic"], window=60.0)
    assert refined is fit and not summary["applied"] and summary["with_markings"] < MIN_WINDOWS
