"""Benchmark of stage 2 (segment): per-class IoU of the classical method on synthetic scenes,
background false positives, time per megapixel of both methods, and a 10 000 × 10 000 px run
with its peak memory.

    .venv/bin/python bench/bench_segment.py [--seeds 0,1,2,3,4] [--cache DIR] [--big 10000]

Scenes: SceneParams(seed, length=80, cell=0.02, density=1500), cached under --cache; the
intensity raster is the scene's point cloud through rasterize_pointcloud on the ortho's grid.
IoU is counted on the ground each sensor sees: in the ortho, off roofs, cars, tree crowns and
poles (synthetic.ortho.covered_area); in the intensity raster, on cells with data; the truth
polygons are moved into point-cloud coordinates by the scene's misalignment. Intersections and
unions are summed over the seeds. A false positive is a marking pixel (anywhere the raster has
data, roofs and cars included) where the truth has none; its share is taken of the visible
truth marking area and split by where it falls: within EDGE_BAND of a truth marking (an
outline drawn a pixel or two fat, which the IoU counts already), or on cars, shadow edges,
kerbs and elsewhere (the background false positives proper). The big raster is a VRT
mosaic of one scene's ortho; each big run is a fresh subprocess reporting its own peak RSS.
The onnx timing uses the YOLO11n-seg test model (tests/data/yolo11n_seg.onnx, a real
network with our 13 class names, so no class map), on 2 onnxruntime threads.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time

import cv2
import numpy as np

CACHE = "/tmp/semreg-bench-segment"
HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = os.path.join(HERE, "..", "tests", "data", "yolo11n_seg.onnx")
GOALS = {"pedestrian_crossing": 0.8, "straight_arrow": 0.8, "straight_left_arrow": 0.8,
         "straight_right_arrow": 0.8, "left_right_arrow": 0.8, "stop_line": 0.8,
         "dashed_lane": 0.6}
FP_GOAL = 0.05
MIN_TRUTH = 0.5            # m² of visible truth per seed below which a class's IoU is noise
KERB_BAND = 0.3            # m either side of the carriageway's edge
EDGE_BAND = 0.06           # m: false positives this close to a truth marking are its outline


def main():
    args = _args()
    os.makedirs(args.cache, exist_ok=True)
    totals = {}
    timing = {}
    for seed in args.seeds:
        folder = _scene(seed, args.cache)
        for sensor in ("ortho", "intensity"):
            stats, seconds, mp = _evaluate(folder, sensor)
            total = totals.setdefault(sensor, {"seeds": []})
            total["seeds"].append(seed)
            total["cell_area"] = stats.pop("cell_area")
            _add(total, stats)
            timing.setdefault(("classical", sensor), []).append(seconds / mp)
        timing.setdefault(("onnx", "ortho"), []).append(_onnx_time(folder))
    _print_iou(totals, len(args.seeds))
    _print_fp(totals)
    print("\ntime per megapixel (s/MP, mean over seeds, 2 cores)")
    for (method, sensor), values in sorted(timing.items()):
        print(f"  {method:9s} {sensor:9s} {np.mean(values):6.3f}")
    if args.big:
        _print_big(_scene(args.seeds[0], args.cache), args)


def _args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0,1,2,3,4",
                        type=lambda s: [int(v) for v in s.split(",")])
    parser.add_argument("--cache", default=CACHE, help="folder for scenes and outputs")
    parser.add_argument("--big", type=int, default=10000,
                        help="edge of the big run in pixels (0: skip it)")
    return parser.parse_args()


# ---------------------------------------------------------------- inputs

def _scene(seed, cache):
    """A cached scene folder with ortho.tif, intensity.tif and the truth."""
    from semantic_registration.core.rasterize import rasterize_pointcloud
    from semantic_registration.core.synthetic.scene import SceneParams, generate_scene

    folder = os.path.join(cache, f"scene_{seed}")
    intensity = os.path.join(folder, "intensity.tif")
    if not os.path.exists(intensity):
        paths = generate_scene(folder, SceneParams(seed=seed, length=80, cell=0.02,
                                                   density=1500))
        rasterize_pointcloud([paths["pointcloud"]], intensity, reference=paths["ortho"])
    return folder


def _truth(folder, grid, sensor):
    """(truth class raster, visible mask, the scene's layout and params) on `grid`."""
    from shapely import affinity
    from shapely import wkb

    from semantic_registration.core.geom_raster import burn
    from semantic_registration.core.synthetic.layout import make_layout
    from semantic_registration.core.synthetic.ortho import covered_area
    from semantic_registration.core.vector_io import read_layer

    scene = json.load(open(os.path.join(folder, "scene.json")))
    p = scene["params"]
    layout = make_layout(p["seed"], p["length"], tuple(p["origin"]))
    rows, _ = read_layer(os.path.join(folder, "markings_truth.gpkg"))
    items = [(wkb.loads(g), a["class_id"]) for g, a in rows]
    if sensor == "intensity":
        m = scene["misalignment"]
        coeffs = [m["a"], m["b"], m["c"], m["d"], m["e"], m["f"]]
        items = [(affinity.affine_transform(g, coeffs), c) for g, c in items]
        hidden = None
    else:
        hidden = burn(grid, [(covered_area(layout, p["seed"]), 1)]) > 0
    return burn(grid, items), hidden, layout, scene


# ---------------------------------------------------------------- measurements

def _evaluate(folder, sensor):
    from semantic_registration.core.raster_io import open_raster, raster_grid
    from semantic_registration.core.segment import segment_markings
    from semantic_registration.core.segment.source import open_source

    raster = os.path.join(folder, f"{sensor}.tif")
    out = os.path.join(folder, f"semantic_{sensor}.tif")
    start = time.perf_counter()
    segment_markings(raster, out, os.path.join(folder, f"markings_{sensor}.gpkg"))
    seconds = time.perf_counter() - start
    source = open_source(raster)
    grid = source.grid
    _, valid = source.read(0, 0, grid.width, grid.height)
    pred = open_raster(out).ReadAsArray()
    truth, hidden, layout, scene = _truth(folder, raster_grid(out), sensor)
    seen = valid if hidden is None else valid & ~hidden
    stats = {"inter": np.zeros(14), "union": np.zeros(14), "truth": np.zeros(14)}
    for c in range(1, 14):
        t, p = (truth == c) & seen, (pred == c) & seen
        stats["inter"][c] += (t & p).sum()
        stats["union"][c] += (t | p).sum()
        stats["truth"][c] += t.sum()
    fp = (pred > 0) & (truth == 0) & valid
    edge = cv2.distanceTransform((truth == 0).astype(np.uint8), cv2.DIST_L2, 3) * grid.dx
    stats["fp"] = {"marking edges": float((fp & (edge <= EDGE_BAND)).sum()),
                   **_fp_by_place(fp & (edge > EDGE_BAND), grid, layout, scene, sensor)}
    stats["marking"] = float(((truth > 0) & seen).sum())
    stats["cell_area"] = grid.dx * grid.dy
    return stats, seconds, grid.width * grid.height / 1e6


def _fp_by_place(fp, grid, layout, scene, sensor):
    """False-positive pixels split by where they fall: cars, shadows, kerbs, elsewhere."""
    from shapely import affinity

    from semantic_registration.core.geom_raster import burn
    from semantic_registration.core.synthetic.ortho import shadow_area

    cars = layout.ortho_cars if sensor == "ortho" else layout.lidar_cars
    places = {"cars": [c.footprint().buffer(0.3) for c in cars],
              "kerbs": [layout.carriageway.boundary.buffer(KERB_BAND)]}
    if sensor == "ortho":
        shade = shadow_area(layout, scene["params"]["seed"])
        places["shadow edges"] = [shade.boundary.buffer(0.2)]
    else:
        m = scene["misalignment"]
        coeffs = [m["a"], m["b"], m["c"], m["d"], m["e"], m["f"]]
        places = {k: [affinity.affine_transform(g, coeffs) for g in v]
                  for k, v in places.items()}
    out, left = {}, fp.copy()
    for name, geoms in places.items():
        inside = burn(grid, [(g, 1) for g in geoms]) > 0
        out[name] = float((left & inside).sum())
        left &= ~inside
    out["elsewhere"] = float(left.sum())
    return out


def _add(total, stats):
    for k, v in stats.items():
        if isinstance(v, dict):
            sub = total.setdefault(k, {})
            for kk, vv in v.items():
                sub[kk] = sub.get(kk, 0.0) + vv
        else:
            total[k] = total.get(k, 0) + v


def _onnx_time(folder):
    """s/MP of the onnx method (YOLO11n-seg test model) on the scene's ortho."""
    from semantic_registration.core.raster_io import raster_grid
    from semantic_registration.core.segment import segment_markings

    raster = os.path.join(folder, "ortho.tif")
    start = time.perf_counter()
    segment_markings(raster, os.path.join(folder, "semantic_onnx.tif"),
                     os.path.join(folder, "markings_onnx.gpkg"), method="onnx", model=MODEL)
    grid = raster_grid(raster)
    return (time.perf_counter() - start) / (grid.width * grid.height / 1e6)


# ---------------------------------------------------------------- the big raster

def _mosaic(folder, edge):
    """A VRT of `edge` × `edge` px tiling the scene's ortho (no pixel copied to disk)."""
    from osgeo import gdal

    src = os.path.join(folder, "ortho.tif")
    ds = gdal.Open(src)
    w, h = ds.RasterXSize, ds.RasterYSize
    gt = ds.GetGeoTransform()
    path = os.path.join(folder, f"mosaic_{edge}.vrt")
    vrt = gdal.GetDriverByName("VRT").Create(path, edge, edge, 3, gdal.GDT_Byte)
    vrt.SetGeoTransform(gt)
    vrt.SetProjection(ds.GetProjection())
    for b in range(1, 4):
        band = vrt.GetRasterBand(b)
        for r0 in range(0, edge, h):
            for c0 in range(0, edge, w):
                cols, rows = min(w, edge - c0), min(h, edge - r0)
                band.SetMetadataItem(
                    f"source_{r0}_{c0}",
                    f"<SimpleSource><SourceFilename relativeToVRT='0'>{src}</SourceFilename>"
                    f"<SourceBand>{b}</SourceBand><SrcRect xOff='0' yOff='0' xSize='{cols}' "
                    f"ySize='{rows}'/><DstRect xOff='{c0}' yOff='{r0}' xSize='{cols}' "
                    f"ySize='{rows}'/></SimpleSource>", "new_vrt_sources")
    vrt = None
    return path


def _print_big(folder, args):
    vrt = _mosaic(folder, args.big)
    print(f"\n{args.big} × {args.big} px ({args.big ** 2 / 1e6:.0f} MP) mosaic of one ortho")
    for method in ("classical", "onnx"):
        report = _child(method, vrt, os.path.join(folder, f"big_{method}.tif"),
                        os.path.join(folder, f"big_{method}.gpkg"))
        per_mp = report["seconds"] / (args.big ** 2 / 1e6)
        print(f"  {method:9s} {report['seconds']:8.1f} s  {per_mp:6.3f} s/MP  peak RSS "
              f"{report['peak_mb']:7.0f} MB  {report['markings']} markings in "
              f"{report['windows']} windows")


def _child(method, raster, out, polygons):
    """Run one big segmentation in a fresh process; its summary plus peak RSS."""
    proc = subprocess.run([sys.executable, __file__, "--child", method, raster, out, polygons],
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _run_child(method, raster, out, polygons):
    from semantic_registration.core.segment import segment_markings

    kw = {"model": MODEL} if method == "onnx" else {}
    summary = segment_markings(raster, out, polygons, method=method, **kw)
    summary["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(summary))


# ---------------------------------------------------------------- tables

def _print_iou(totals, n_seeds):
    from semantic_registration.core.classes import CLASSES

    print(f"per-class IoU, classical method, {n_seeds} seeds; visible truth area in m² "
          f"(IoU over less than {MIN_TRUTH} m² is not shown)")
    print(f"  {'class':30s} {'ortho':>7s} {'m²':>6s} {'intensity':>10s} {'m²':>6s}   goal")
    for c in CLASSES:
        cells = []
        for sensor in ("ortho", "intensity"):
            t = totals[sensor]
            area = t["truth"][c.id] * t["cell_area"] / len(t["seeds"])
            iou = f"{t['inter'][c.id] / t['union'][c.id]:.3f}" if area >= MIN_TRUTH else "-"
            cells += [iou, f"{t['truth'][c.id] * t['cell_area']:.1f}"]
        goal = GOALS.get(c.name)
        print(f"  {c.name:30s} {cells[0]:>7s} {cells[1]:>6s} {cells[2]:>10s} {cells[3]:>6s}   "
              f"{'≥ %.1f' % goal if goal else ''}")


def _print_fp(totals):
    print(f"\nbackground false positives, share of the visible marking area (goal < {FP_GOAL:.0%})")
    for sensor, t in totals.items():
        fp = t["fp"]
        parts = ", ".join(f"{k} {v / t['marking']:.1%}" for k, v in fp.items())
        background = sum(v for k, v in fp.items() if k != "marking edges")
        print(f"  {sensor:9s} {sum(fp.values()) / t['marking']:6.1%}  background "
              f"{background / t['marking']:5.1%}  ({parts})")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        _run_child(*sys.argv[2:6])
    else:
        main()
