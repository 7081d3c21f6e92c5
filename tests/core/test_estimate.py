import numpy as np
import pytest

from semantic_registration.core.errors import EstimationError
from semantic_registration.core.estimate import (fit_robust, fit_transform, fit_weighted,
                                                 leave_one_out)
from semantic_registration.core.transform import Affine

TRUE = Affine(1.0021, -0.0349, 0.0351, 0.9985, -91000.4, 8700.9)  # absolute, TWD97-sized


def _pairs(n=30, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    src = np.column_stack([rng.uniform(250000, 250100, n), rng.uniform(2650000, 2650060, n)])
    dst = np.column_stack(TRUE.apply(src[:, 0], src[:, 1])) + rng.normal(0, noise, (n, 2))
    return src, dst


def test_affine_exact_in_million_metre_coordinates():
    src, dst = _pairs()
    fit = fit_transform(src, dst)
    x, y = fit.transform.apply(src[:, 0], src[:, 1])
    assert np.abs(x - dst[:, 0]).max() < 1e-6 and np.abs(y - dst[:, 1]).max() < 1e-6
    assert fit.stats()["rmse_2d"] < 1e-6


def test_noise_level_and_standard_errors_are_estimated():
    src, dst = _pairs(n=200, noise=0.01, seed=1)
    fit = fit_transform(src, dst)
    assert fit.sigma0 == pytest.approx(0.01, rel=0.15)
    assert 0 < fit.std_errors["e"] < 0.01 and set(fit.std_errors) == set("abcdef")


def test_similarity_and_translation_models():
    t = Affine.similarity(1.001, 1.5, 0.7, -0.3, about=(250050, 2650030))
    rng = np.random.default_rng(2)
    src = np.column_stack([rng.uniform(250000, 250100, 20), rng.uniform(2650000, 2650060, 20)])
    dst = np.column_stack(t.apply(src[:, 0], src[:, 1]))
    sim = fit_transform(src, dst, "similarity").transform
    assert sim.a == pytest.approx(t.a, abs=1e-9) and sim.b == pytest.approx(t.b, abs=1e-9)
    assert np.abs(np.column_stack(sim.apply(src[:, 0], src[:, 1])) - dst).max() < 1e-6
    shift = fit_transform(src, src + [0.5, -0.25], "translation").transform
    assert (shift.e, shift.f) == pytest.approx((0.5, -0.25))


def test_collinear_points_are_refused_with_advice():
    src = np.column_stack([np.linspace(0, 100, 10) + 250000, np.full(10, 2650000.0)])
    with pytest.raises(EstimationError, match="collinear"):
        fit_transform(src, src + 1.0)


def test_too_few_pairs_names_the_count():
    src, dst = _pairs(n=2)
    with pytest.raises(EstimationError, match="2 point pairs cannot determine a affine"):
        fit_transform(src, dst)


def test_weak_geometry_is_warned():
    src, dst = _pairs(n=4)
    assert any("only 4 pairs" in w for w in fit_transform(src, dst).warnings)


def test_leave_one_out_flags_the_blunder():
    src, dst = _pairs(n=12, noise=0.005, seed=3)
    dst[5] += [0.5, 0.0]
    loo = np.hypot(*leave_one_out(src, dst).T)
    assert int(np.argmax(loo)) == 5 and loo[5] > 0.4


def _pairs_with_local_bias(truth, width, bias_cm, seed=3):
    """1000 pairs on an 80 m × `width` area, 2 cm noise plus a constant bias per 8 m stretch
    of each half of it (markings segmented a little differently in the two sensors)."""
    rng = np.random.default_rng(seed)
    src = np.column_stack([rng.uniform(0, 80, 1000), rng.uniform(-width / 2, width / 2, 1000)])
    src += (250000, 2650000)
    dst = np.column_stack(truth.apply(src[:, 0], src[:, 1]))
    stretch = ((src[:, 0] - 250000) // 8).astype(int) * 2 + (src[:, 1] > 2650000)
    bias = rng.normal(0, bias_cm / 100, (stretch.max() + 1, 2))
    return src, dst + bias[stretch] + rng.normal(0, 0.02, dst.shape)


def _error_off_the_strip(fitted, truth, offset=25.0):
    x, y = np.meshgrid(np.linspace(250000, 250080, 9), 2650000 + np.array([-offset, offset]))
    return np.hypot(*(np.array(fitted.apply(x, y)) - np.array(truth.apply(x, y)))).max()


def test_auto_keeps_a_similarity_on_a_road_strip():
    truth = Affine.similarity(1.002, 1.2, 0.4, -0.6, about=(250040, 2650000))
    src, dst = _pairs_with_local_bias(truth, width=16, bias_cm=1.0)
    auto, affine = fit_transform(src, dst, "auto"), fit_transform(src, dst, "affine")
    assert auto.model == "similarity" and auto.selection["spread_ratio"] < 0.4
    assert _error_off_the_strip(auto.transform, truth) < _error_off_the_strip(
        affine.transform, truth)


def test_auto_takes_the_affine_when_an_area_shows_real_shear():
    truth = Affine(1.003, 0.004, -0.001, 0.997, 12.0, -7.0)
    src, dst = _pairs_with_local_bias(truth, width=60, bias_cm=0.3)
    auto = fit_transform(src, dst, "auto")
    assert auto.model == "affine"
    cv = auto.selection["cv_rmse"]
    assert cv["affine"] < 0.95 * cv["similarity"]
    assert _error_off_the_strip(auto.transform, truth) < 0.03


def test_auto_keeps_the_similarity_over_an_area_without_shear():
    truth = Affine.similarity(0.998, -3.0, 0.2, 0.9, about=(250040, 2650000))
    src, dst = _pairs_with_local_bias(truth, width=60, bias_cm=0.3)
    auto = fit_transform(src, dst, "auto")
    assert auto.model == "similarity" and "cv_rmse" in auto.selection


def test_auto_on_too_few_pairs_is_a_similarity():
    src, dst = _pairs(n=6, noise=0.005, seed=4)
    auto = fit_transform(src, dst, "auto")
    assert auto.model == "similarity" and "cv_rmse" not in auto.selection


def _across(normals):
    """Information matrices of pairs that each fix the shift along one normal only."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return np.einsum("ni,nj->nij", n, n)


def test_weighted_pairs_count_only_the_directions_they_fix():
    rng = np.random.default_rng(3)
    src, dst = _pairs(n=60)
    normals = rng.normal(size=(60, 2))
    info = _across(normals)
    # errors of half a metre along each pair's line, which the pair does not fix
    along = np.column_stack([-normals[:, 1], normals[:, 0]])
    along /= np.linalg.norm(along, axis=1, keepdims=True)
    noisy = dst + along * rng.uniform(-0.5, 0.5, (60, 1))
    fit = fit_weighted(src, noisy, info, "affine")
    assert _largest(fit.transform, TRUE, src) < 1e-6
    assert _largest(fit_transform(src, noisy).transform, TRUE, src) > 0.05


def test_a_few_windows_off_by_centimetres_barely_move_the_robust_fit():
    rng = np.random.default_rng(5)
    src, dst = _pairs(n=80)
    info = np.broadcast_to(np.eye(2) / 2, (80, 2, 2))
    noisy = dst + rng.normal(0, 0.002, (80, 2))
    # a tenth of the windows, all at one end, pushed 6 cm one way: a marking segmented on
    # one side only
    far = np.argsort(src[:, 0])[-8:]
    noisy[far, 1] += 0.06
    robust = fit_robust(src, noisy, info, "affine").transform
    plain = fit_weighted(src, noisy, info, "affine").transform
    assert _largest(robust, TRUE, src) < 0.005 < _largest(plain, TRUE, src)


def test_pairs_on_parallel_lines_cannot_fix_the_transform():
    src, dst = _pairs(n=30)
    info = _across(np.tile([0.0, 1.0], (30, 1)))
    with pytest.raises(EstimationError, match="too few directions"):
        fit_weighted(src, dst, info, "translation")


def test_the_distortion_prior_bends_a_strip_towards_the_similarity_only():
    rng = np.random.default_rng(4)
    sheared = Affine(1.0008, 0.0015, 0.0, 0.9992, 10.0, -5.0)      # x/y scales and a shear
    similar = Affine.similarity(1.0003, 0.2, 10.0, -5.0)
    info = np.broadcast_to(np.eye(2) / 2, (80, 2, 2))
    # over an area, the prior leaves the shear the pairs clearly show
    area = rng.uniform(0, 40, (80, 2))
    dst = np.column_stack(sheared.apply(*area.T)) + rng.normal(0, 0.003, (80, 2))
    kept = fit_weighted(area, dst, info, "affine", distortion=1e-3).transform
    plain = fit_weighted(area, dst, info, "similarity").transform
    assert _largest(kept, sheared, area) < 0.01 < _largest(plain, sheared, area)
    # in a 2 m strip along a road, a tilt of the cross-road terms is noise: the prior holds it
    strip = np.column_stack([rng.uniform(0, 80, 80), rng.uniform(0, 2, 80)])
    dst = np.column_stack(similar.apply(*strip.T)) + rng.normal(0, 0.003, (80, 2))
    off_road = np.array([[0.0, 30.0], [80.0, 30.0], [40.0, -30.0]])
    bent = fit_weighted(strip, dst, info, "affine", distortion=1e-3).transform
    free = fit_weighted(strip, dst, info, "affine").transform
    assert _largest(bent, similar, off_road) < 0.5 * _largest(free, similar, off_road)


def _largest(t, truth, points):
    return float(np.max(np.hypot(*(np.array(t.apply(*points.T)) -
                                   np.array(truth.apply(*points.T))))))
