"""The MLS drive simulator: file format, truth, density, intensity, shadows, misalignment."""
import os

import laspy
import numpy as np
import pytest
import shapely

from semantic_registration.core.errors import Cancelled, InputError
from semantic_registration.core.progress import Progress
from semantic_registration.core.raster_io import crs_wkt, same_crs
from semantic_registration.core.synthetic.layout import LANE_W, Box, make_layout, markings_union
from semantic_registration.core.synthetic.lidar import TRUTH, simulate_drive
from semantic_registration.core.transform import Affine

WKT = crs_wkt("EPSG:3826")


def _centre(lay):
    x0, y0, x1, y1 = lay.bounds
    return (x0 + x1) / 2, (y0 + y1) / 2


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    """A misaligned drive over a 40 m scene: (layout, misalignment, path, summary, points)."""
    lay = make_layout(5, length=40)
    mis = Affine.similarity(1.002, 1.5, 0.8, -0.6, about=_centre(lay))
    path = str(tmp_path_factory.mktemp("drive") / "cloud.laz")
    summary = simulate_drive(lay, path, mis, WKT, density=300.0, seed=1)
    return lay, mis, path, summary, laspy.read(path)


def _true_xy(las, mis):
    return mis.inverse().apply(np.asarray(las.x), np.asarray(las.y))


def test_file_is_laz_las14_with_the_crs(drive):
    _, _, path, summary, las = drive
    assert path.endswith(".laz") and las.header.are_points_compressed
    assert (las.header.version.major, las.header.version.minor) == (1, 4)
    assert las.header.point_format.id in (6, 7)
    assert las.header.global_encoding.wkt
    wkts = [v.string for v in las.header.vlrs
            if isinstance(v, laspy.vlrs.known.WktCoordinateSystemVlr)]
    assert len(wkts) == 1 and same_crs(wkts[0], WKT)
    assert len(las.points) == summary["points"] > 100_000
    assert np.all(las.classification == 0)              # left for the pipeline to classify
    assert np.all(np.diff(las.gps_time[::1000]) > -0.02)  # time runs with the drive


def test_truth_holds_ground_and_every_object_kind(drive):
    _, _, _, summary, las = drive
    codes, counts = np.unique(las.truth_class, return_counts=True)
    assert set(codes) == set(TRUTH.values())
    assert dict(zip(codes.tolist(), counts.tolist())) == {
        TRUTH[k]: v for k, v in summary["truth_counts"].items()}
    assert summary["truth_counts"]["ground"] > 0.5 * summary["points"]


def _band_density(las, lay, mis, lo=1.0, hi=3.0):
    """Median ground points per m² 1–3 m either side of the trajectory, per metre along it."""
    x, y = _true_xy(las, mis)
    ground = np.asarray(las.truth_class) == TRUTH["ground"]
    (ax, ay), (bx, by) = np.asarray(lay.trajectory.coords)
    u = np.array([bx - ax, by - ay]) / np.hypot(bx - ax, by - ay)
    along = (x - ax) * u[0] + (y - ay) * u[1]
    lateral = np.abs(-(x - ax) * u[1] + (y - ay) * u[0])
    sel = ground & (lateral >= lo) & (lateral < hi)
    x0, _, x1, _ = lay.bounds
    start = np.ceil(x0 + 3 - ax)
    slices = np.arange(start, x1 - 3 - ax)
    counts = np.histogram(along[sel], bins=np.append(slices, slices[-1] + 1))[0]
    return np.median(counts) / (2 * (hi - lo))


@pytest.mark.parametrize("density", [200.0, 400.0])
def test_density_beside_the_vehicle_is_the_requested_one(tmp_path, density):
    lay = make_layout(2, length=40)
    path = str(tmp_path / "d.laz")
    summary = simulate_drive(lay, path, Affine(), density=density)
    measured = _band_density(laspy.read(path), lay, Affine())
    assert measured == pytest.approx(density, rel=0.2)
    assert summary["density"] == pytest.approx(density, rel=0.2)


def test_density_falls_with_range(drive):
    lay, mis, _, _, las = drive
    near = _band_density(las, lay, mis, 1.0, 3.0)
    far = _band_density(las, lay, mis, 6.0, 8.0)     # geometry alone: about a sixth
    assert far < 0.3 * near


def test_paint_returns_far_more_than_asphalt(drive):
    lay, mis, _, _, las = drive
    x, y = _true_xy(las, mis)
    road = (np.asarray(las.truth_class) == TRUTH["ground"]) & lay.on_carriageway(x, y)
    paint = markings_union(lay)
    painted = road & shapely.contains_xy(paint, x, y)
    asphalt = road & ~shapely.contains_xy(paint.buffer(0.1), x, y)
    intensity = np.asarray(las.intensity, float)
    assert painted.sum() > 1000
    assert intensity[painted].mean() >= 3 * intensity[asphalt].mean()


def test_a_car_casts_a_scan_shadow(tmp_path):
    lay = make_layout(5, length=40)
    x0, ry = lay.origin[0], lay.road_y
    car_y = ry + LANE_W / 2                             # the opposite lane, beside the vehicle
    lay.lidar_cars = [Box(x0 + 6.0, car_y, 4.6, 1.8, 1.5, 0.0, "car")]
    path = str(tmp_path / "s.laz")
    simulate_drive(lay, path, Affine(), density=300.0)
    las = laspy.read(path)
    x, y = np.asarray(las.x), np.asarray(las.y)
    ground = np.asarray(las.truth_class) == TRUTH["ground"]
    far_side = (y > car_y + 1.1) & (y < car_y + 2.6)    # just behind the car, seen from the road

    def per_m2(xa, xb):
        return np.count_nonzero(ground & far_side & (x > xa) & (x < xb)) / ((xb - xa) * 1.5)

    assert np.count_nonzero(np.asarray(las.truth_class) == TRUTH["car"]) > 500
    behind, open_road = per_m2(x0 + 5.0, x0 + 7.0), per_m2(x0 + 30.0, x0 + 34.0)
    assert open_road > 30
    assert behind < 0.1 * open_road


def test_misalignment_moves_x_y_only(drive):
    lay, mis, _, _, las = drive
    x, y = _true_xy(las, mis)
    z = np.asarray(las.z)
    truth = np.asarray(las.truth_class)
    x0, y0, x1, y1 = lay.bounds
    assert x.min() >= x0 - 1e-3 and x.max() <= x1 + 1e-3
    assert y.min() >= y0 - 1e-3 and y.max() <= y1 + 1e-3
    ground = truth == TRUTH["ground"]
    off = np.abs(z[ground] - lay.ground_height(x[ground], y[ground]))
    assert np.percentile(off, 98) < 0.03
    poles = np.array([(p.x, p.y, p.radius) for p in lay.poles])
    pole = truth == TRUTH["pole"]

    def off_surface(px, py):
        dist = np.hypot(px[:, None] - poles[:, 0], py[:, None] - poles[:, 1]) - poles[:, 2]
        return np.abs(dist).min(axis=1)

    assert np.percentile(off_surface(x[pole], y[pole]), 95) < 0.03
    raw = off_surface(np.asarray(las.x)[pole], np.asarray(las.y)[pole])
    assert np.median(raw) > 0.3                         # the file itself is misaligned


def test_drift_grows_along_the_drive(tmp_path):
    lay = make_layout(2, length=40)
    plain, drifted = str(tmp_path / "a.laz"), str(tmp_path / "b.laz")
    simulate_drive(lay, plain, Affine(), density=200.0)
    simulate_drive(lay, drifted, Affine(), density=200.0, drift=(1.0, -0.5))
    a, b = laspy.read(plain), laspy.read(drifted)
    driven = 10.0 * np.asarray(a.gps_time)              # metres at 10 m/s
    assert np.allclose(b.x - a.x, 0.01 * driven, atol=2e-3)
    assert np.allclose(b.y - a.y, -0.005 * driven, atol=2e-3)
    assert np.array_equal(a.z, b.z)


def test_same_seed_same_points_other_seed_other_noise(tmp_path):
    lay = make_layout(2, length=40)
    paths = [str(tmp_path / f"{k}.laz") for k in "abc"]
    for path, seed in zip(paths, (4, 4, 5)):
        simulate_drive(lay, path, Affine(), density=200.0, seed=seed)
    a, b, c = (laspy.read(p) for p in paths)
    for dim in ("X", "Y", "Z", "intensity", "gps_time", "truth_class"):
        assert np.array_equal(a[dim], b[dim])
    assert not np.array_equal(a.intensity[:1000], c.intensity[:1000])


def test_cancel_raises_and_leaves_no_file(tmp_path):
    calls = []

    def cancel_on_third_check():
        calls.append(1)
        return len(calls) >= 3

    path = tmp_path / "c.laz"
    with pytest.raises(Cancelled):
        simulate_drive(make_layout(2, length=40), str(path), Affine(), density=200.0,
                       progress=Progress(is_cancelled=cancel_on_third_check))
    assert not path.exists() and os.listdir(tmp_path) == []


@pytest.mark.parametrize("name, density", [("cloud.txt", 300.0), ("cloud.laz", 0.0)])
def test_bad_arguments_are_input_errors(tmp_path, name, density):
    with pytest.raises(InputError):
        simulate_drive(make_layout(2, length=40), str(tmp_path / name), Affine(),
                       density=density)
