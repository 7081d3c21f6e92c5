"""Corridor registration's parts without QGIS: the correction, the plan, the adjustment and
the engine (sequential and a real local Dask cluster)."""
import json

import laspy
import numpy as np
import pytest

from semantic_registration.core.corridor.across import across, agreeing
from semantic_registration.core.corridor.adjust import build_corridor
from semantic_registration.core.corridor.correction import (Corridor, read_corridor_json,
                                                             write_corridor_json)
from semantic_registration.core.corridor.engine import dask_available, run_tasks
from semantic_registration.core.corridor.guide import (GUIDE_OFFSET, GUIDE_ROTATION,
                                                       guide_affine, guide_specs, merged,
                                                       placed_by)
from semantic_registration.core.corridor.plan import plan_segments
from semantic_registration.core.corridor.plot import _note
from semantic_registration.core.errors import InputError, RefusedError
from semantic_registration.core.estimate import fit_robust
from semantic_registration.core.match.refine import DISTORTION
from semantic_registration.core.transform import Affine

X0, Y0 = 250000.0, 2650000.0


def _coefs(affine):
    return [affine.a, affine.b, affine.c, affine.d, affine.e, affine.f]


def _corridor():
    knots = [Affine.similarity(1.0, 0.02, 0.5, -0.3, about=(X0, Y0)),
             Affine.similarity(1.0003, -0.01, 0.62, -0.2, about=(X0 + 40, Y0)),
             Affine.similarity(0.9998, 0.0, 0.4, -0.5, about=(X0 + 80, Y0))]
    return Corridor([2.0, 6.0, 10.0], [_coefs(k) for k in knots], "EPSG:3826"), knots


def test_correction_is_each_knot_at_its_time_and_continuous_between(tmp_path):
    corridor, knots = _corridor()
    x, y = np.full(3, X0 + 30.0), np.full(3, Y0 + 5.0)
    for t, knot in zip(corridor.at, knots):
        got = np.ravel(corridor.apply(x[:1], y[:1], [t]))
        assert np.allclose(got, np.ravel(knot.apply(x[:1], y[:1])), rtol=0, atol=1e-8)
        before = corridor.apply(x[:1], y[:1], [t - 1e-7])
        after = corridor.apply(x[:1], y[:1], [t + 1e-7])
        assert np.hypot(before[0] - after[0], before[1] - after[1])[0] < 1e-6
    # halfway between two knots: the mean of their mapped positions; the ends hold
    mid = np.ravel(corridor.apply(x[:1], y[:1], [4.0]))
    assert np.allclose(mid, np.mean([knots[0].apply(x[0], y[0]), knots[1].apply(x[0], y[0])],
                                    axis=0), rtol=0, atol=1e-8)
    assert np.allclose(np.ravel(corridor.apply(x[:1], y[:1], [-5.0])),
                       knots[0].apply(x[0], y[0]), rtol=0, atol=1e-8)
    path = tmp_path / "corridor.json"
    write_corridor_json(path, corridor)
    again = read_corridor_json(path)
    assert np.array_equal(again.coefs, corridor.coefs) and again.parameter == "gps_time"


def test_a_file_that_is_no_corridor_is_named(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(json.dumps({"type": "affine", "a": 1}))
    with pytest.raises(InputError, match="t.json is not a corridor"):
        read_corridor_json(path)


def _tile(path, x, y, t=None):
    header = laspy.LasHeader(point_format=6 if t is not None else 0, version="1.4")
    header.scales, header.offsets = [0.001] * 3, [X0, Y0, 0.0]
    las = laspy.LasData(header)
    las.x, las.y, las.z = x, y, np.zeros_like(x)
    if t is not None:
        las.gps_time = t
    las.write(str(path))
    return str(path)


def test_plan_cuts_by_gps_time_and_lists_only_the_tiles_a_segment_touches(tmp_path):
    t = np.linspace(0.0, 12.0, 24001)             # 10 m/s along x for 120 m
    x, y = X0 + 10.0 * t, Y0 + np.sin(t) * 3.0
    tiles = [_tile(tmp_path / f"t{k}.laz", x[m], y[m], t[m])
             for k, m in enumerate([x < X0 + 60, x >= X0 + 60])]
    plan = plan_segments(tiles, 40.0)
    assert plan.parameter == "gps_time" and len(plan.segments) >= 3
    # the track: where the drive was per half second (the points' mean position then)
    track = np.array(plan.track)
    assert np.allclose(track[:, 1], X0 + 10.0 * track[:, 0], rtol=0, atol=0.01)
    edges = [(s.lo, s.hi) for s in plan.segments]
    assert edges[0][0] <= 0.0 and edges[-1][1] > 12.0
    assert all(a[1] == b[0] for a, b in zip(edges, edges[1:]))    # no gap, no overlap
    assert plan.segments[0].tiles == [tiles[0]] and plan.segments[-1].tiles == [tiles[1]]


def test_plan_without_gps_time_goes_along_the_drive_axis(tmp_path):
    s = np.linspace(0.0, 100.0, 5001)
    x, y = X0 + s * 0.6, Y0 + s * 0.8                  # a drive heading 53° off east
    plan = plan_segments([_tile(tmp_path / "a.las", x, y)], 25.0)
    assert plan.parameter == "distance" and len(plan.segments) == 4
    (ax, ay), (bx, by) = plan.path
    assert np.hypot(bx - ax, by - ay) == pytest.approx(100.0, abs=0.01)
    assert abs((bx - ax) * 0.8 - (by - ay) * 0.6) < 0.01        # along the drive
    # its track: the axis line's two ends at their distances along it
    assert np.allclose(plan.track, [[0.0, ax, ay], [np.hypot(bx - ax, by - ay), bx, by]])


def _tracked_corridor():
    """_corridor() with a straight track along y = Y0 + 0.5 (on cell centres of a 1 m grid),
    10 m/s from X0 + 0.5 at t = 0: a place's parameter is then np.interp of its x."""
    corridor, _ = _corridor()
    corridor.track = np.array([[t, X0 + 0.5 + 10.0 * t, Y0 + 0.5] for t in (0.0, 4.0, 12.0)])
    return corridor


def test_shift_field_holds_the_correction_at_each_cell(tmp_path):
    from osgeo import gdal

    from semantic_registration.core.corridor.shift_field import write_shift_field

    corridor = _tracked_corridor()
    path = write_shift_field(str(tmp_path / "shift.tif"), corridor, cell=1.0, buffer=6.0)
    ds = gdal.Open(path)
    assert ds.RasterCount == 2 and ds.GetRasterBand(1).DataType == gdal.GDT_Float32
    assert [ds.GetRasterBand(b).GetDescription() for b in (1, 2)] == ["dx", "dy"]
    assert "3826" in ds.GetProjection() and ds.GetRasterBand(1).GetUnitType() == "m"
    nodata = ds.GetRasterBand(1).GetNoDataValue()
    dx, dy = (ds.GetRasterBand(b).ReadAsArray().astype(float) for b in (1, 2))
    g = ds.GetGeoTransform()
    x = g[0] + g[1] * (np.arange(ds.RasterXSize) + 0.5)
    y = g[3] + g[5] * (np.arange(ds.RasterYSize) + 0.5)
    gx, gy = np.meshgrid(x, y)
    track = corridor.track
    t = np.interp(gx, track[:, 1], track[:, 0])       # the nearest track point's time
    ex, ey = corridor.apply(gx.ravel(), gy.ravel(), t.ravel())
    ex, ey = ex.reshape(gx.shape) - gx, ey.reshape(gy.shape) - gy
    # distance to the track: across it, and beyond its ends
    beyond = np.maximum(track[0, 1] - gx, 0) + np.maximum(gx - track[-1, 1], 0)
    inside = np.hypot(gy - track[0, 2], beyond) <= 6.0
    assert inside.sum() > 1000 and (~inside).sum() > 0
    assert np.abs(dx[inside] - ex[inside]).max() < 1e-5
    assert np.abs(dy[inside] - ey[inside]).max() < 1e-5
    assert (dx[~inside] == nodata).all() and (dy[~inside] == nodata).all()
    # the correction varies along the drive: the field is not one shift
    assert np.ptp(dx[inside]) > 0.1


def test_shift_field_needs_the_track(tmp_path):
    from semantic_registration.core.corridor.shift_field import write_shift_field

    with pytest.raises(InputError, match="no track"):
        write_shift_field(str(tmp_path / "s.tif"), _corridor()[0])
    with pytest.raises(InputError, match="positive lengths"):
        write_shift_field(str(tmp_path / "s.tif"), _tracked_corridor(), cell=0.0)
    assert not list(tmp_path.iterdir())


def test_the_track_survives_the_json(tmp_path):
    corridor = _tracked_corridor()
    write_corridor_json(tmp_path / "c.json", corridor)
    assert np.array_equal(read_corridor_json(tmp_path / "c.json").track, corridor.track)


TRACK = [[t, X0 + 10.0 * t, Y0 + 30.0] for t in np.arange(0.0, 20.5, 0.5)]   # 10 m/s along x


def _result(i, centre, affine, status="ok", verdict="ok"):
    """Segment i of 40 m (4 s); registered ones carry windows across the road at its centre
    that `affine` fits exactly."""
    result = {"index": i, "centre": centre, "lo": 4.0 * i, "hi": 4.0 * i + 4, "points": 1000,
              "status": status, "verdict": verdict, "kept": 50,
              "bounds": (X0 + 40 * i, Y0, X0 + 40 * i + 40, Y0 + 60),
              "transform": dict(zip("abcdef", _coefs(affine))), "reason": "too few markings"}
    if status == "ok":
        src = np.column_stack([np.full(9, X0 + 10.0 * centre), Y0 + np.linspace(22, 38, 9)])
        result["windows"] = {"src": src.tolist(),
                             "dst": np.column_stack(affine.apply(*src.T)).tolist(),
                             "information": np.broadcast_to(np.eye(2) / 2, (9, 2, 2)).tolist()}
    return result


def test_refused_and_outlying_segments_are_bridged_and_flagged():
    shift = [Affine.similarity(1.0, 0.0, 0.5 + 0.01 * i, -0.3) for i in range(5)]
    results = [_result(0, 2.0, shift[0]), _result(1, 6.0, shift[1], "refused", "failed"),
               _result(2, 10.0, Affine.similarity(1.0, 0.0, 1.5, -0.3)),   # 1 m off
               _result(3, 14.0, shift[3]), _result(4, 18.0, shift[4], verdict="doubtful")]
    corridor = build_corridor(results, "EPSG:3826", "gps_time", None, TRACK)
    flags = {k["segment"]: k for k in corridor.knots}
    assert corridor.extra["flagged_segments"] == [1, 2, 4]
    assert "failed" in flags[1]["reason"] and "neighbours" in flags[2]["reason"]
    assert "doubtful" in flags[4]["reason"]
    assert [k["windows"] for k in corridor.knots if "edge" not in k] == [9, 0, 0, 9, 0]
    x, y = np.array([X0 + 100.0]), np.array([Y0 + 30.0])
    for t in (6.0, 10.0):       # bridged: the line between segments 0 and 3
        gx, _ = corridor.apply(x, y, [t])
        assert gx[0] - x[0] == pytest.approx(0.5 + 0.03 * (t - 2.0) / 12.0, abs=1e-6)
    # the line goes on to where the last trusted segment ends, and holds after it
    gx, _ = corridor.apply(np.repeat(x, 2), np.repeat(y, 2), [16.0, 18.0])
    assert gx - x[0] == pytest.approx([0.535, 0.535], abs=1e-6)
    accepted = build_corridor(results, "EPSG:3826", "gps_time", None, TRACK,
                              accept_doubtful=True)
    assert accepted.extra["flagged_segments"] == [1, 2]


def test_windows_across_the_road_hold_a_bridged_segment_across_it_only():
    """The drive's last segment is refused, its lines 5 cm further left than its neighbours
    put them, their windows carrying information across the track only (across.py): its
    knot stays bridged and flagged, follows its lines across the road and its neighbours
    along it (the windows' 20 cm along the road, which they cannot see, count for nothing),
    and the fit reaches to where the segment ends."""
    shift = Affine.similarity(1.0, 0.0, 0.5, -0.3)
    results = [_result(i, 4.0 * i + 2, shift) for i in range(4)]
    results.append(_result(4, 18.0, shift, "refused", "failed"))
    src = np.column_stack([X0 + 10.0 * np.linspace(16.5, 19.5, 9), np.full(9, Y0 + 33.0)])
    results[4]["across_windows"] = {
        "src": src.tolist(), "dst": (src + [0.7, -0.25]).tolist(),
        "information": np.broadcast_to([[0.0, 0.0], [0.0, 1.0]], (9, 2, 2)).tolist()}
    corridor = build_corridor(results, "EPSG:3826", "gps_time", None, TRACK)
    knot = [k for k in corridor.knots if k["segment"] == 4 and "edge" not in k][0]
    assert corridor.extra["flagged_segments"] == [4]
    assert knot["bridged"] and knot["across_only"] and knot["windows"] == 9
    assert "failed" in knot["reason"]
    assert corridor.knots[-1]["edge"] == "end" and corridor.at.max() == 20.0
    x, y = np.array([X0 + 190.0]), np.array([Y0 + 33.0])
    gx, gy = corridor.apply(x, y, [19.0])
    assert gx[0] - x[0] == pytest.approx(0.5, abs=0.005)
    assert gy[0] - y[0] == pytest.approx(-0.25, abs=0.005)
    assert "across the road its own 9 windows hold it" in _note(knot)
    without = build_corridor(results[:4] + [{**results[4], "across_windows": None}],
                             "EPSG:3826", "gps_time", None, TRACK)
    assert without.apply(x, y, [19.0])[1][0] - y[0] == pytest.approx(-0.3, abs=1e-6)


def test_windows_across_the_road_count_only_when_they_agree():
    rng = np.random.default_rng(2)
    t = np.linspace(40.0, 44.0, 20)
    ramp = 0.02 + 0.01 * (t - 40.0) + rng.normal(0, 0.002, 20)       # found their lines
    assert list(agreeing(ramp, t)) == list(range(20))
    stray = ramp.copy()
    stray[[3, 11]] += 0.12                                           # two on the next line
    assert list(agreeing(stray, t)) == [i for i in range(20) if i not in (3, 11)]
    split = np.where(np.arange(20) % 2, ramp, ramp + 0.1)            # half of them there
    assert len(agreeing(split, t)) == 0
    assert len(agreeing(ramp[:5], t[:5])) == 0                        # too few to tell


def test_information_across_the_track_keeps_only_that_direction():
    normals = np.array([[0.0, 1.0], [-0.6, 0.8]])
    info = np.array([np.eye(2) / 2, [[0.36, 0.48], [0.48, 0.64]]])
    kept = across(info, normals)
    assert kept[0] == pytest.approx(np.array([[0.0, 0.0], [0.0, 0.5]]))
    # the second window's paint fixes (0.6, 0.8), which is 0.28 of the way across the track
    assert kept[1] == pytest.approx(0.28 ** 2 * np.outer(normals[1], normals[1]))
    along = np.array([[1.0, 0.0], [0.8, 0.6]])
    assert np.einsum("mi,mij,mj->m", along, kept, along) == pytest.approx([0.0, 0.0])


def test_the_joint_fit_keeps_a_drifting_heading_rigid_beside_the_track():
    """The truth: a shift that bends along the drive (sideways as fast as a GNSS outage's
    ramp does) and a slowly turning heading, rigid at each moment; windows within 4 m of
    the track, good to a centimetre. Each segment's own affine (fitted as the chain's
    refinement fits one) turns by what its few metres across the road cannot pin down; the
    knots fitted together on the same windows, rigid, stay right 30 m from the track. (A fit
    that turned the windows about the knots' places rather than the vehicle's took the bend
    for heading: 5.7 cm off there.)"""
    rng = np.random.default_rng(7)

    def truth(x, y, t):
        th = np.radians(0.05) * np.sin(t / 40.0)
        sx, sy = 0.6 + 0.0005 * t ** 2, -0.3 + 0.02 * t + 0.004 * t ** 2
        cx, cy = X0 + 10.0 * t, Y0 + 30.0
        dx, dy = x - cx, y - cy
        return (cx + np.cos(th) * dx - np.sin(th) * dy + sx,
                cy + np.sin(th) * dx + np.cos(th) * dy + sy)

    results, own = [], []
    for i in range(5):
        t = rng.uniform(4.0 * i, 4.0 * i + 4, 100)
        src = np.column_stack([X0 + 10.0 * t, Y0 + 30.0 + rng.uniform(-4, 4, 100)])
        dst = np.column_stack(truth(*src.T, t)) + rng.normal(0, 0.01, (100, 2))
        info = np.broadcast_to(np.eye(2) / 2, (100, 2, 2))
        fit = fit_robust(src, dst, info, "affine", DISTORTION).transform
        own.append(_coefs(fit))
        result = _result(i, 4.0 * i + 2, fit)
        result["windows"] = {"src": src.tolist(), "dst": dst.tolist(),
                             "information": info.tolist()}
        results.append(result)
    joint = build_corridor(results, "EPSG:3826", "gps_time", None, TRACK)
    separate = Corridor([r["centre"] for r in results], own, "EPSG:3826")
    t = np.linspace(2.0, 18.0, 50)
    x, y = X0 + 10.0 * t, np.full(50, Y0 + 60.0)          # 30 m beside the track
    tx, ty = truth(x, y, t)
    err = {name: np.hypot(*(np.array(c.apply(x, y, t)) - (tx, ty))).max()
           for name, c in (("joint", joint), ("separate", separate))}
    assert err["joint"] < 0.03 and err["separate"] > 2.5 * err["joint"]


def test_knots_at_the_joins_follow_a_drift_that_waves_within_segments():
    """A shift that waves with a period of three segments, windows exact to 2 mm along the
    whole drive: the fitted correction, with knots at the segments' centres and joins, stays
    within 8 mm of it on the track, where the truth itself drawn linear between the centres
    alone is off by more than 2 cm. Each join knot is marked, trusted between trusted
    segments, and the report has its row."""
    rng = np.random.default_rng(5)
    track = [[t, X0 + 10.0 * t, Y0 + 30.0] for t in np.arange(0.0, 32.5, 0.5)]

    def shift(t):
        return 0.05 * np.sin(2 * np.pi * t / 12.0), 0.03 * np.cos(2 * np.pi * t / 12.0)

    results = []
    for i in range(8):
        t = rng.uniform(4.0 * i, 4.0 * i + 4, 120)
        src = np.column_stack([X0 + 10.0 * t, Y0 + 30.0 + rng.uniform(-4, 4, 120)])
        dst = src + np.column_stack(shift(t)) + rng.normal(0, 0.002, (120, 2))
        result = _result(i, 4.0 * i + 2, Affine())
        result["windows"] = {"src": src.tolist(), "dst": dst.tolist(),
                             "information": np.broadcast_to(np.eye(2) / 2, (120, 2, 2)).tolist()}
        results.append(result)
    corridor = build_corridor(results, "EPSG:3826", "gps_time", None, track)
    joins = [k for k in corridor.knots if k.get("edge") == "join"]
    assert [k["segment"] for k in joins] == list(range(7))
    assert [k["next_segment"] for k in joins] == list(range(1, 8))
    assert not any(k["bridged"] for k in joins) and corridor.extra["flagged_segments"] == []
    t = np.linspace(0.0, 32.0, 400)
    x, y = X0 + 10.0 * t, np.full(400, Y0 + 30.0)
    sx, sy = shift(t)
    gx, gy = corridor.apply(x, y, t)
    assert np.hypot(gx - x - sx, gy - y - sy).max() < 0.008
    centres = [4.0 * i + 2 for i in range(8)]
    coarse = Corridor(centres, [_coefs(Affine.similarity(1.0, 0.0, *shift(c))) for c in centres],
                      "EPSG:3826")
    cx, cy = coarse.apply(x, y, t)
    assert np.hypot(cx - x - sx, cy - y - sy).max() > 0.02


def test_paint_beside_the_track_only_keeps_the_heading_small():
    """Windows within 3 m of the track, good to a centimetre, on a drive whose heading is
    right: so close to the track they hardly fix a heading, and over twelve segments the bend
    prior alone would let it drift along a line (HEADING_SIGMA); 30 m beside the track the
    correction stays within 1.2 cm."""
    rng = np.random.default_rng(3)
    track = [[t, X0 + 10.0 * t, Y0 + 30.0] for t in np.arange(0.0, 48.5, 0.5)]
    results = []
    for i in range(12):
        t = rng.uniform(4.0 * i, 4.0 * i + 4, 60)
        src = np.column_stack([X0 + 10.0 * t, Y0 + 30.0 + rng.uniform(-3, 3, 60)])
        dst = src + [0.4, -0.2] + rng.normal(0, 0.01, (60, 2))
        result = _result(i, 4.0 * i + 2, Affine.similarity(1.0, 0.0, 0.4, -0.2))
        result["windows"] = {"src": src.tolist(), "dst": dst.tolist(),
                             "information": np.broadcast_to(np.eye(2) / 2, (60, 2, 2)).tolist()}
        results.append(result)
    corridor = build_corridor(results, "EPSG:3826", "gps_time", None, track)
    t = np.linspace(0.0, 48.0, 200)
    x, y = X0 + 10.0 * t, np.full(200, Y0 + 60.0)
    gx, gy = corridor.apply(x, y, t)
    assert np.hypot(gx - x - 0.4, gy - y + 0.2).max() < 0.012      # 2.1 cm without it


def test_no_trusted_segment_is_refused_with_the_reasons():
    results = [_result(0, 2.0, Affine(), "refused", "failed")]
    with pytest.raises(RefusedError, match="segment 0: refused, verdict failed: too few markings"):
        build_corridor(results, "EPSG:3826", "gps_time", None, TRACK)


def test_segments_refused_by_their_verification_between_trusted_ones_are_tried_again():
    track = [[t, X0 + 10.0 * t, Y0 + 30.0] for t in np.arange(0.0, 36.5, 0.5)]
    status = ["doubtful", "ok", "doubtful", "failed", "ok", "refused", "refused", "doubtful",
              "failed"]
    results = [_result(i, 4.0 * i + 2, Affine.similarity(1.0, 0.0, 0.5 + 0.01 * i, -0.3),
                       "ok" if v == "ok" else "refused", v) for i, v in enumerate(status)]
    specs = [{"folder": f"segment_{i:03d}", "params": {"max_offset": 3.0, "cell_size": 0.05}}
             for i in range(len(status))]
    first = build_corridor(results, "EPSG:3826", "gps_time", None, track)
    second = guide_specs(results, specs, first)
    # 2 and 3 lie between trusted ones within reach; not 0 (trusted on one side only), not
    # 5 and 6 (no markings: their chain stopped before a verification), nor 7 and 8 (none
    # trusted within reach on one side)
    assert [s["folder"] for s in second] == ["segment_002/guided", "segment_003/guided"]
    assert [s["guide"]["between"] for s in second] == [[1, 4], [1, 4]]
    assert second[1]["params"] == {"max_offset": GUIDE_OFFSET, "max_rotation": GUIDE_ROTATION,
                                   "cell_size": 0.05}
    assert specs[2]["params"]["max_offset"] == 3.0          # the first try's spec as it was
    for spec in second:
        centre = results[int(spec["folder"][8:11])]["centre"]
        assert [spec["guide"]["transform"][k] for k in "abcdef"] == \
            pytest.approx(first.coefficients([centre])[0].tolist(), abs=1e-12)
    assert guide_affine(second[0]) == Affine(**second[0]["guide"]["transform"])
    assert guide_affine(specs[0]) is None
    assert placed_by([1, 4]) == "where segments 1 and 4 place it"


def test_a_second_try_that_registers_replaces_the_first_and_one_that_does_not_says_why():
    results = [_result(i, 4.0 * i + 2, Affine(), "refused", "doubtful") for i in range(3)]
    again = [{**_result(0, 2.0, Affine.similarity(1.0, 0.0, 0.3, 0.1)),
              "guide": {"between": [-1, 1]}},
             {**_result(2, 10.0, Affine(), "refused", "failed"), "guide": {"between": [1, 3]},
              "reason": "the markings disagree"}]
    out = merged(results, again)
    assert out[0]["status"] == "ok" and out[0]["transform"]["e"] == 0.3
    assert out[0]["first_try"]["verdict"] == "doubtful"
    assert out[1] == results[1]
    assert out[2]["status"] == "refused" and out[2]["verdict"] == "doubtful"
    assert out[2]["reason"].startswith("too few markings. A second try")
    assert "where segments 1 and 3 place it" in out[2]["reason"]
    assert "the markings disagree" in out[2]["reason"]


def _spec(i, payload):
    return {"segment": {"index": i, "lo": float(i), "hi": i + 1.0, "tiles": []},
            "folder": f"segment_{i:03d}", "payload": payload}


def test_sequential_engine_retries_once_and_carries_on():
    calls = []

    def flaky(spec):
        calls.append(spec["segment"]["index"])
        if spec["payload"] == "always" or (spec["payload"] == "once" and calls.count(1) == 1):
            raise OSError("disk went away")
        return {"index": spec["segment"]["index"], "status": "ok"}

    specs = [_spec(0, "fine"), _spec(1, "once"), _spec(2, "always"), _spec(3, "fine")]
    results, about = run_tasks(flaky, specs, engine="sequential")
    assert about == {"engine": "sequential"}
    assert [r["status"] for r in results] == ["ok", "ok", "error", "ok"]
    assert calls == [0, 1, 1, 2, 2, 3] and "disk went away" in results[2]["reason"]


@pytest.mark.skipif(not dask_available(), reason="dask.distributed is not installed")
def test_dask_engine_reports_a_failed_task_without_stopping_the_others():
    # json.dumps: a real function the workers can import; a set cannot be serialised
    specs = [_spec(0, "fine"), _spec(1, {1, 2}), _spec(2, "fine")]
    seen = []
    results, about = run_tasks(json.dumps, specs, engine="dask", workers=2,
                               on_result=seen.append)
    assert about["engine"] == "dask" and about["workers"] == 2
    assert json.loads(results[0])["payload"] == "fine" and json.loads(results[2])
    assert results[1]["status"] == "error" and "set" in results[1]["reason"]
    assert len(seen) == 3


def test_applied_point_by_point_across_chunks_and_joins(tmp_path):
    from semantic_registration.core.apply_corridor import apply_corridor_to_las

    corridor, _ = _corridor()
    t = np.linspace(0.0, 12.0, 12001)
    x, y = X0 + 10.0 * t, Y0 + 3.0 * np.cos(t)
    src = _tile(tmp_path / "d.laz", x, y, t)
    dst = tmp_path / "out" / "d.laz"
    assert apply_corridor_to_las(src, str(dst), corridor, chunk_size=777) == len(t)
    out, inp = laspy.read(str(dst)), laspy.read(src)
    x, y = np.asarray(inp.x), np.asarray(inp.y)      # as stored: millimetres
    ex, ey = corridor.apply(x, y, inp.gps_time)
    assert np.hypot(out.x - ex, out.y - ey).max() < 0.001
    assert np.array_equal(out.gps_time, inp.gps_time)
    # the shift it applied changes smoothly: no jump between neighbouring points anywhere
    moved = np.hypot(np.diff(out.x - x), np.diff(out.y - y))
    assert moved.max() < 0.0015


def test_a_cloud_without_gps_time_is_refused_by_name(tmp_path):
    from semantic_registration.core.apply_corridor import apply_corridor_to_las

    src = _tile(tmp_path / "plain.las", np.array([X0, X0 + 1]), np.array([Y0, Y0]))
    with pytest.raises(InputError, match="plain.las has no GPS time"):
        apply_corridor_to_las(src, str(tmp_path / "out.las"), _corridor()[0])
    assert not (tmp_path / "out.las").exists()


def _utm_tile(path, t):
    """A drive along x in TWD97 / TM2 (the corridor's CRS), stored in UTM 51N, the CRS in the
    file; returns (path, its x and y in TM2)."""
    import pyproj

    x, y = X0 + 10.0 * t, Y0 + 3.0 * np.cos(t)
    ux, uy = pyproj.Transformer.from_crs(3826, 32651, always_xy=True).transform(x, y)
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales, header.offsets = [0.001] * 3, [np.floor(ux.min()), np.floor(uy.min()), 0.0]
    header.add_crs(pyproj.CRS.from_epsg(32651))
    las = laspy.LasData(header)
    las.x, las.y, las.z, las.gps_time = ux, uy, np.zeros_like(ux), t
    las.intensity = np.full(len(t), 100)
    las.write(str(path))
    return str(path), x, y


def test_points_in_another_crs_are_moved_into_the_orthos(tmp_path):
    from semantic_registration.core.raster_io import crs_wkt
    from semantic_registration.core.rasterize.reproject import Reprojection

    t = np.linspace(0.0, 12.0, 1201)
    src, x, y = _utm_tile(tmp_path / "utm.laz", t)
    las = laspy.read(src)
    moved = Reprojection(las.header.parse_crs().to_wkt(), crs_wkt("EPSG:3826"),
                         (las.x.min(), las.y.min(), las.x.max(), las.y.max()))
    assert not moved.identity
    mx, my = moved.xy(las.x, las.y)
    assert np.hypot(mx - x, my - y).max() < 0.002     # the file's millimetre, PROJ's nothing
    box = moved.bounds((las.x.min(), las.y.min(), las.x.max(), las.y.max()))
    assert box[0] <= x.min() and box[2] >= x.max() and box[1] <= y.min() and box[3] >= y.max()
    same = Reprojection(crs_wkt("EPSG:3826"), crs_wkt("+proj=tmerc +lat_0=0 +lon_0=121 "
                                                      "+k=0.9999 +x_0=250000 +y_0=0 "
                                                      "+ellps=GRS80 +units=m"), box)
    assert same.identity          # one CRS spelled two ways: nothing is transformed


def test_a_segment_of_a_drive_in_another_crs_is_extracted_in_the_orthos(tmp_path):
    from semantic_registration.core.corridor.extract import extract_points
    from semantic_registration.core.corridor.plan import Segment
    from semantic_registration.core.raster_io import crs_wkt
    from semantic_registration.core.rasterize.reproject import to_ortho

    t = np.linspace(0.0, 12.0, 1201)
    src, x, y = _utm_tile(tmp_path / "utm.laz", t)
    moved = to_ortho([src], crs_wkt("EPSG:3826"))
    plan = plan_segments([src], 40.0, reprojection=moved)
    track = np.array(plan.track)
    assert np.abs(track[:, 1] - np.interp(track[:, 0], t, x)).max() < 0.01   # in TM2
    out = str(tmp_path / "seg.laz")
    extract = extract_points(Segment(0, 2.0, 6.0, [src]), "gps_time", None, out, moved)
    seg = laspy.read(out)
    keep = (t >= 2.0) & (t < 6.0)
    assert extract.points == keep.sum() == len(seg.points)
    assert seg.header.parse_crs().to_epsg() == 3826
    assert np.hypot(seg.x - x[keep], seg.y - y[keep]).max() < 0.002
    assert np.array_equal(seg.gps_time, t[keep]) and (seg.intensity == 100).all()
    assert extract.bounds[0] == pytest.approx(x[keep].min(), abs=0.002)


def test_a_correction_applied_to_a_file_in_another_crs_writes_the_orthos(tmp_path):
    from semantic_registration.core.apply_corridor import apply_corridor_to_las

    corridor, _ = _corridor()
    t = np.linspace(0.0, 12.0, 1201)
    src, x, y = _utm_tile(tmp_path / "utm.laz", t)
    apply_corridor_to_las(src, str(tmp_path / "out.laz"), corridor, chunk_size=500)
    out = laspy.read(str(tmp_path / "out.laz"))
    assert out.header.parse_crs().to_epsg() == 3826
    ex, ey = corridor.apply(x, y, t)
    assert np.hypot(out.x - ex, out.y - ey).max() < 0.002


def test_a_drive_without_crs_is_refused_before_any_segment(tmp_path):
    from osgeo import gdal, osr

    from semantic_registration.core.corridor.run import register_corridor
    from semantic_registration.core.errors import CrsError

    ortho = str(tmp_path / "ortho.tif")
    ds = gdal.GetDriverByName("GTiff").Create(ortho, 100, 100, 3)
    ds.SetGeoTransform((X0 - 10, 0.5, 0, Y0 + 40, 0, -0.5))
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(3826)
    ds.SetProjection(srs.ExportToWkt())
    ds = None
    t = np.linspace(0.0, 3.0, 301)
    tile = _tile(tmp_path / "bare.laz", X0 + 10.0 * t, Y0 + np.zeros_like(t), t)
    with pytest.raises(CrsError, match="bare.laz has no CRS"):
        register_corridor(ortho, [tile], str(tmp_path / "run"))
    assert not list((tmp_path / "run").glob("segment_*"))
