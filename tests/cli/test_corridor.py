"""A drifting drive registered piece by piece through the real qgis_process, on a local Dask
cluster of two workers: the middle segment has no paint (refused, bridged, flagged), a rerun
skips every finished segment, and semreg:applytransform takes the corridor correction."""
import json

import laspy
import numpy as np
import pytest

from semantic_registration.core.corridor.correction import read_corridor_json
from semantic_registration.tests.core.crs_copies import reprojected

pytestmark = pytest.mark.slow

# three 40 m segments; the middle one's paint is gone, and 4 m beyond it, so its chain stops
# before a verification and it has no second try (seed 2: the outer two register)
SCENE = {"seed": 2, "length": 120.0, "cell": 0.05, "density": 200.0, "tile_length": 40.0,
         "bare": ((0.3, 0.7),), "outage": (0.7, 30.0, 0.15), "junction_every": 80.0}
ARGS = ["SEGMENT_LENGTH=40", "MAX_OFFSET=2", "MAX_ROTATION=2", "WORKERS=2"]


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    from semantic_registration.core.synthetic.corridor import CorridorParams, generate_corridor

    return generate_corridor(str(tmp_path_factory.mktemp("drive")), CorridorParams(**SCENE))


def _register(qgis_process, drive, folder, *extra):
    tiles = [f"POINTCLOUDS={t}" for t in drive["laz"]]
    return qgis_process("--json", "run", "semreg:registercorridor", "--",
                        f"ORTHO={drive['vrt']}", *tiles, *ARGS, *extra,
                        f"OUTPUT_FOLDER={folder}")


@pytest.fixture(scope="module")
def run(qgis_process, drive, tmp_path_factory):
    folder = tmp_path_factory.mktemp("corridor")
    code, doc, _, err = _register(qgis_process, drive, folder, "WRITE_REGISTERED=true")
    assert code == 0, err
    return folder, doc["results"], err


def _corridor(path):
    return read_corridor_json(path)


def test_drift_corrected_along_the_drive(run, drive):
    from semantic_registration.core.synthetic.corridor_eval import corridor_errors

    folder, results, _ = run
    manifest = json.loads((folder / "corridor_manifest.json").read_text())
    assert manifest["engine"] == {"engine": "dask", "scheduler": "local", "workers": 2}
    assert results["N_SEGMENTS"] == 3 and results["N_TRUSTED"] == 2
    doc = json.loads((folder / "corridor.json").read_text())
    assert doc["type"] == "corridor" and doc["parameter"] == "gps_time"
    assert doc["crs"] == "EPSG:3826" and doc["direction"] == "pointcloud_to_reference"
    errors = corridor_errors(drive["laz"], _corridor(drive["truth"]),
                             _corridor(results["CORRIDOR"]))
    assert errors["rms_before"] > 0.3                 # the drift is there …
    assert errors["rms_after"] < 0.1 * errors["rms_before"]   # … and mostly gone
    trusted = [k for k in _corridor(results["CORRIDOR"]).knots if not k["bridged"]]
    near = [b for b in errors["bins"] if any(abs(b["t0"] + 1 - _centre(folder, k["segment"]))
                                             < 1.5 for k in trusted)]
    assert near and max(b["rms_after"] for b in near) < 0.05


def _centre(folder, index):
    return json.loads((folder / f"segment_{index:03d}" / "segment.json").read_text())["centre"]


def test_shift_field_is_the_correction_per_place(run, qgis_app):
    from osgeo import gdal
    from qgis.core import QgsRasterLayer

    folder, results, _ = run
    path = results["SHIFT_FIELD"]
    manifest = json.loads((folder / "corridor_manifest.json").read_text())
    assert path == str(folder / "corridor_shift.tif") == manifest["shift_field"]
    layer = QgsRasterLayer(path, "shift")
    assert layer.isValid() and layer.bandCount() == 2
    assert layer.crs().authid() == "EPSG:3826"
    ds = gdal.Open(path)
    g, nodata = ds.GetGeoTransform(), ds.GetRasterBand(1).GetNoDataValue()
    dx, dy = (ds.GetRasterBand(b).ReadAsArray().astype(float) for b in (1, 2))
    assert dx[0, 0] == nodata and dy[-1, -1] == nodata     # corners: beyond the reach
    corridor = _corridor(results["CORRIDOR"])
    assert len(corridor.track) > 20                 # a position per half second of drive
    for t, x, y in corridor.track:                  # cells the drive passed over
        col, row = int((x - g[0]) // g[1]), int((y - g[3]) // g[5])
        cx, cy = g[0] + g[1] * (col + 0.5), g[3] + g[5] * (row + 0.5)
        at, _ = corridor.parameter_at(np.array([cx]), np.array([cy]))
        ex, ey = corridor.apply([cx], [cy], at)
        assert abs(dx[row, col] - (ex[0] - cx)) < 1e-5 and abs(dy[row, col] - (ey[0] - cy)) < 1e-5
        # and near the correction at the time the drive passed (the cell's centre is up to
        # 0.7 m, a few hundredths of a second, from where the track passed)
        vx, vy = corridor.apply([cx], [cy], [t])
        assert np.hypot(dx[row, col] - (vx[0] - cx), dy[row, col] - (vy[0] - cy)) < 0.005


def test_refused_segment_is_bridged_and_flagged(run, drive):
    folder, results, err = run
    assert results["FLAGGED"] == "1"
    corridor = _corridor(results["CORRIDOR"])
    centres = [i for i, k in enumerate(corridor.knots) if "edge" not in k]
    assert [corridor.knots[i]["segment"] for i in centres] == [0, 1, 2]
    knot = corridor.knots[centres[1]]
    assert knot["bridged"] and knot["status"] == "refused" and knot["reason"]
    assert knot["windows"] == 0 and corridor.knots[centres[0]]["windows"] > 0
    assert "segment 1 bridged" in err
    # no estimate of its own: its neighbours' windows carry the correction across it (at its
    # centre 2.8 cm from the truth; the line between the neighbours' own transforms, 3.0 cm)
    x0, y0, x1, y1 = json.loads((folder / "segment_001" / "segment.json").read_text())["bounds"]
    x, y, t = [(x0 + x1) / 2], [(y0 + y1) / 2], [corridor.at[centres[1]]]
    fitted, truth = corridor.apply(x, y, t), _corridor(drive["truth"]).apply(x, y, t)
    assert np.hypot(fitted[0][0] - truth[0][0], fitted[1][0] - truth[1][0]) < 0.06
    assert not (folder / "segment_001" / "run" / "transform.json").exists()
    report = (folder / "corridor_report.html").read_text()
    # a row per knot: the bridged segment's, and the joins on either side of it
    assert report.count("<svg") == 1 and report.count("<td>yes</td>") == 3
    assert [k.get("edge") for k in corridor.knots if k["bridged"]] == ["join", None, "join"]


def test_a_guided_second_try_registers_from_the_drives_own_coordinates(run, drive, tmp_path):
    """A segment's second try (core/corridor/guide.py) on segment 0: its points moved first
    by a guess 14 cm off the truth, registered within the small prior, the result composed
    back onto the drive's own coordinates, windows and all."""
    from semantic_registration.core.corridor.guide import GUIDE_OFFSET, GUIDE_ROTATION
    from semantic_registration.core.corridor.plan import Plan
    from semantic_registration.core.corridor.task import run_segment, segment_spec
    from semantic_registration.core.pipeline import ortho_grid
    from semantic_registration.core.rasterize.reproject import to_ortho
    from semantic_registration.core.transform import Affine

    folder, _, _ = run
    manifest = json.loads((folder / "corridor_manifest.json").read_text())
    plan = Plan.from_dict(manifest["plan"])
    first = json.loads((folder / "segment_000" / "segment.json").read_text())
    truth = _corridor(drive["truth"])
    guess = Affine.similarity(1.0, 0.0, 0.12, -0.07).compose(
        Affine(*truth.coefficients([first["centre"]])[0]))
    reg = {**manifest["shape"]["register"], "max_offset": GUIDE_OFFSET,
           "max_rotation": GUIDE_ROTATION}
    spec = segment_spec(plan.segments[0], plan, drive["vrt"], str(tmp_path), reg, 4.0,
                        to_ortho(drive["laz"], ortho_grid(drive["vrt"]).crs_wkt))
    spec["guide"] = {"transform": {k: getattr(guess, k) for k in "abcdef"}, "between": [-1, 1]}
    result = run_segment(spec)
    assert result["status"] == "ok" and result["verdict"] == "ok", result.get("reason")
    assert result["guide"] == spec["guide"]
    found = Affine(**result["transform"])
    x0, y0, x1, y1 = first["bounds"]
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    own = np.array(Affine(**first["transform"]).apply(cx, cy))
    assert np.hypot(*(np.array(found.apply(cx, cy)) - own)) < 0.02      # as the first try
    assert np.hypot(*(np.array(guess.apply(cx, cy)) - own)) > 0.1       # not the guess
    src, dst = np.array(result["windows"]["src"]), np.array(result["windows"]["dst"])
    assert len(src) >= 6
    assert np.median(np.hypot(*(np.array(found.apply(*src.T)) - dst.T))) < 0.02


def test_a_segment_held_back_gives_its_lines_across_the_road_when_they_agree(run, drive):
    """Across-the-road windows (core/corridor/across.py) on the run's real rasters. Segment 0
    held back as if refused, under a correction 3.6 cm off the truth: its paint windows find
    their lines and agree; those kept fix only the direction across the track, and there
    they lie within 3.5 cm of the truth (1.5 cm in the median); the bare segment 1 has none.
    Segment 2 held back instead, under the correction segment 0 carries over the bare
    segment 1 into segment 2's outage ramp (5–23 cm off): some windows find their line and
    some the next, they disagree, and none is used."""
    from semantic_registration.core.corridor.across import across_windows
    from semantic_registration.core.corridor.adjust import build_corridor
    from semantic_registration.core.corridor.correction import Corridor
    from semantic_registration.core.corridor.plan import Plan

    folder, _, _ = run
    plan = Plan.from_dict(json.loads((folder / "corridor_manifest.json").read_text())["plan"])
    results = json.loads((folder / "segments.json").read_text())
    held_back = [{**r, "status": "refused", "verdict": "doubtful"} if r["index"] == 0 else r
                 for r in results]
    truth = _corridor(drive["truth"])
    centres = [r["centre"] for r in results]
    near = Corridor(centres, truth.coefficients(centres) + [0, 0, 0, 0, 0.03, -0.02],
                    "EPSG:3826", knots=[{"segment": r["index"], "bridged": r["index"] != 2}
                                        for r in results], track=plan.track)
    found = across_windows(held_back, near, plan.track)
    assert list(found) == [0]
    src, dst = np.array(found[0]["src"]), np.array(found[0]["dst"])
    info = np.array(found[0]["information"])
    assert len(src) >= 6
    t, _ = near.parameter_at(src[:, 0], src[:, 1])
    track = np.array(plan.track)
    ahead = np.column_stack([np.interp(t + 0.5, track[:, 0], track[:, k])
                             - np.interp(t - 0.5, track[:, 0], track[:, k]) for k in (1, 2)])
    along = ahead / np.hypot(*ahead.T)[:, None]
    normal = np.column_stack([-along[:, 1], along[:, 0]])
    assert np.abs(np.einsum("mi,mij,mj->m", along, info, along)).max() < 1e-9
    off = np.abs(np.einsum("mi,mi->m", dst - np.column_stack(truth.apply(*src.T, t)), normal))
    assert off.max() < 0.035 and np.median(off) < 0.015
    fitted = build_corridor([{**r, "across_windows": found.get(r["index"])} for r in held_back],
                            "EPSG:3826", plan.parameter, plan.path, plan.track)
    knot = [k for k in fitted.knots if k["segment"] == 0 and "edge" not in k][0]
    assert knot["bridged"] and knot["across_only"] and knot["windows"] == len(src)
    results[2] = {**results[2], "status": "refused", "verdict": "doubtful"}
    held = build_corridor(results, "EPSG:3826", plan.parameter, plan.path, plan.track)
    assert across_windows(results, held, plan.track) == {}


def test_rerun_skips_finished_segments(run, qgis_process, drive):
    folder, results, _ = run
    stamps = {p: p.stat().st_mtime_ns for p in folder.glob("segment_*/segment.json")}
    before = json.loads((folder / "corridor.json").read_text())
    code, doc, _, err = _register(qgis_process, drive, folder)
    assert code == 0, err
    assert doc["results"]["N_SKIPPED"] == 3 and len(stamps) == 3
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert json.loads((folder / "corridor.json").read_text())["knots"] == before["knots"]


def test_applytransform_takes_the_corridor(run, qgis_process, drive, tmp_path):
    folder, results, _ = run
    tile = drive["laz"][1]
    code, doc, _, err = qgis_process("--json", "run", "semreg:applytransform", "--",
                                     f"INPUTS={tile}", f"TRANSFORM={results['CORRIDOR']}",
                                     f"OUTPUT_FOLDER={tmp_path}")
    assert code == 0, err
    mine = laspy.read(doc["results"]["OUTPUT_FILES"][0])
    theirs = laspy.read(results["REGISTERED"][1])     # the run's own corrected copy
    assert len(mine.points) == len(theirs.points) > 0
    assert np.abs(np.asarray(mine.x) - np.asarray(theirs.x)).max() < 1e-6
    original = laspy.read(tile)
    x, y = _corridor(results["CORRIDOR"]).apply(original.x, original.y, original.gps_time)
    assert np.hypot(mine.x - x, mine.y - y).max() < 0.001


def test_no_step_at_segment_joins(run, drive):
    """Points on both sides of every join are moved by the smooth correction (within 1 mm),
    where the two segments' own transforms disagree by more than that."""
    folder, results, _ = run
    corridor = _corridor(results["CORRIDOR"])
    segments = json.loads((folder / "segments.json").read_text())
    joins = [s["hi"] for s in segments[:-1]] + list(corridor.at)
    own = {s["index"]: s["transform"] for s in segments if s["status"] == "ok"}
    checked = 0
    for tile, registered in zip(drive["laz"], results["REGISTERED"]):
        src, out = laspy.read(tile), laspy.read(registered)
        t = np.asarray(src.gps_time)
        for join in joins:
            near = np.abs(t - join) < 0.05
            if not near.any():
                continue
            x, y = np.asarray(src.x)[near], np.asarray(src.y)[near]
            sx, sy = corridor.apply(x, y, t[near])
            moved = np.hypot(np.asarray(out.x)[near] - sx, np.asarray(out.y)[near] - sy)
            assert moved.max() < 0.001, (tile, join)
            checked += 1
    assert checked >= len(joins)
    a, b = own[0], own[2]   # the two trusted segments' transforms at their shared footprint
    x, y = np.asarray(laspy.read(drive["laz"][1]).x), np.asarray(laspy.read(drive["laz"][1]).y)
    step = np.hypot(a["a"] * x + a["b"] * y + a["e"] - (b["a"] * x + b["b"] * y + b["e"]),
                    a["c"] * x + a["d"] * y + a["f"] - (b["c"] * x + b["d"] * y + b["f"]))
    # applying them piece by piece would leave steps (two affines agree only along a line)
    assert np.median(step) > 0.001


@pytest.fixture(scope="module")
def utm_run(qgis_process, drive, tmp_path_factory):
    """The same drive delivered in UTM zone 51N (EPSG:32651) against the ortho's TWD97 / TM2
    (EPSG:3826): another projection, about 0.8° of grid rotation and 300 ppm of scale."""
    tiles = tmp_path_factory.mktemp("utm_tiles")
    utm = {**drive, "laz": [reprojected(t, tiles, 32651) for t in drive["laz"]]}
    folder = tmp_path_factory.mktemp("corridor_utm")
    code, doc, _, err = _register(qgis_process, utm, folder, "WRITE_REGISTERED=true")
    assert code == 0, err
    return utm, folder, doc["results"]


def test_a_drive_in_another_crs_registers_as_well(utm_run, run, drive):
    from semantic_registration.core.synthetic.corridor_eval import corridor_errors

    _, folder, results = utm_run
    doc = json.loads((folder / "corridor.json").read_text())
    assert doc["crs"] == "EPSG:3826"            # the correction is in the ortho's CRS
    assert results["N_TRUSTED"] == run[1]["N_TRUSTED"]
    truth = _corridor(drive["truth"])
    # the correction applies to points in the ortho's CRS: the drive's own (TM2) tiles
    same = corridor_errors(drive["laz"], truth, _corridor(run[1]["CORRIDOR"]))
    other = corridor_errors(drive["laz"], truth, _corridor(results["CORRIDOR"]))
    assert other["rms_after"] < 0.1 * other["rms_before"]
    assert other["rms_after"] < same["rms_after"] + 0.01
    # the drive's track, and so the shift field, lie on the ortho in its CRS
    from osgeo import gdal

    track, g = _corridor(results["CORRIDOR"]).track, gdal.Info(drive["vrt"], format="json")
    (x0, y0), (x1, y1) = g["cornerCoordinates"]["lowerLeft"], g["cornerCoordinates"]["upperRight"]
    assert ((track[:, 1] > x0) & (track[:, 1] < x1) & (track[:, 2] > y0)
            & (track[:, 2] < y1)).all()


def test_applying_it_writes_the_ortho_crs(utm_run, drive):
    utm, _, results = utm_run
    corridor = _corridor(results["CORRIDOR"])
    for original, registered in zip(drive["laz"], results["REGISTERED"]):
        out, src = laspy.read(registered), laspy.read(original)
        assert out.header.parse_crs().to_epsg() == 3826
        assert np.array_equal(out.gps_time, src.gps_time)
        x, y = corridor.apply(src.x, src.y, src.gps_time)
        # PROJ there and back, and a millimetre of storage in each file
        assert np.hypot(out.x - x, out.y - y).max() < 0.002
