"""Benchmark of stage 2 (segment): per-class IoU of a segmentation method (the classical one,
or the shipped network with --method learned) on synthetic scenes at several cell sizes,
tuning and held-out seeds apart, background false positives, time per megapixel, and a
10 000 × 10 000 px run with its peak memory.

    .venv/bin/python bench/bench_segment.py [--seeds 0,1,2,3,4] [--held-out 100,101,102]
        [--cells 0.02,0.05,0.10] [--cache DIR] [--big 10000] [--no-timing] [--json FILE]
        [--randomized] [--method classical|learned]

Scenes: SceneParams(seed, length=80, cell=CELL, density=1500) for each cell size (the ortho's
GSD; the intensity raster is the scene's point cloud through rasterize_pointcloud on the
ortho's grid, with its default 3 px maximum filter), cached under --cache. The rules are tuned
on --seeds only; --held-out seeds are never looked at while tuning and are reported apart.
The network trained on seeds 5000 and up (tools/train_segmenter.py): every seed here is
unseen by it.
IoU is counted on the ground each sensor sees: in the ortho, off roofs, cars, tree crowns and
poles (synthetic.ortho.covered_area); in the intensity raster, on cells with data; the truth
polygons are moved into point-cloud coordinates by the scene's misalignment. Per class and
sensor: the median and 10th percentile of the per-scene IoU over the scenes holding at least
MIN_TRUTH m² of it, and the IoU of the sums over all scenes ("pooled"). A false positive is a
marking pixel (anywhere the raster has data, roofs and cars included) where the truth has
none; its share is taken of the visible truth marking area and split by where it falls:
within EDGE_BAND (or EDGE_PIXELS cells) of a truth marking (an outline drawn a pixel or two
fat, which the IoU counts already), or on cars, shadow edges, kerbs and elsewhere (the
background false positives proper). The big raster is a VRT mosaic of one scene's ortho;
each big run is a fresh subprocess reporting its own peak RSS. The onnx timing uses the
YOLO11n-seg test model (tests/data/yolo11n_seg.onnx, a real network with our 13 class names,
so no class map), on 2 onnxruntime threads.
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
GOALS = {"pedestrian_crossing": (0.8, 0.6), "straight_arrow": (0.8, 0.6),
         "straight_left_arrow": (0.8, 0.6), "straight_right_arrow": (0.8, 0.6),
         "left_right_arrow": (0.8, 0.6), "stop_line": (0.8, 0.6), "dashed_lane": (0.6, None)}
FP_GOAL = 0.05
MIN_TRUTH = 0.5            # m² of visible truth in a scene below which its IoU is noise
KERB_BAND = 0.3            # m either side of the carriageway's edge
EDGE_BAND = 0.06           # m: false positives this close to a truth marking are its outline
EDGE_PIXELS = 1.5          # … or this many cells, at coarse cells
SENSORS = ["ortho", "intensity"]
RANDOMIZED = False         # set by --randomized: scenes drawn by random_scene_params
METHOD = "classical"       # set by --method


def main():
    args = _args()
    os.makedirs(args.cache, exist_ok=True)
    report = {}
    timing = {}
    for cell in args.cells:
        for split, seeds in (("tuning", args.seeds), ("held-out", args.held_out)):
            if not seeds:
                continue
            runs = {sensor: [] for sensor in SENSORS}
            for seed in seeds:
                try:
                    folder = _scene(seed, cell, args.cache)
                except ValueError as exc:      # the generator's own failure: say so, go on
                    print(f"seed {seed} at {cell:g} m: no scene ({exc})")
                    continue
                for sensor in SENSORS:
                    stats, seconds, mp = _evaluate(folder, sensor)
                    runs[sensor].append(stats)
                    timing.setdefault((METHOD, sensor), []).append(seconds / mp)
                if args.timing and cell == args.cells[0] and split == "tuning":
                    timing.setdefault(("onnx", "ortho"), []).append(_onnx_time(folder))
            summary = {sensor: _summary(r) for sensor, r in runs.items()}
            report[f"{cell:g} m {split}"] = {"seeds": seeds, **summary}
            _print_iou(summary, cell, split, seeds)
            _print_fp(summary)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    if args.timing:
        print("\ntime per megapixel (s/MP, mean over scenes, 2 cores)")
        for (method, sensor), values in sorted(timing.items()):
            print(f"  {method:9s} {sensor:9s} {np.mean(values):6.3f}")
    if args.big:
        _print_big(_scene(args.seeds[0], args.cells[0], args.cache), args)


def _args():
    def ints(s):
        return [int(v) for v in s.split(",") if v]

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0,1,2,3,4", type=ints,
                        help="tuning seeds")
    parser.add_argument("--held-out", default="100,101,102,103,104", type=ints,
                        help="seeds never tuned on, reported apart ('' for none)")
    parser.add_argument("--cells", default="0.02,0.05,0.10",
                        type=lambda s: [float(v) for v in s.split(",")])
    parser.add_argument("--cache", default=CACHE, help="folder for scenes and outputs")
    parser.add_argument("--big", type=int, default=10000,
                        help="edge of the big run in pixels (0: skip it)")
    parser.add_argument("--no-timing", dest="timing", action="store_false",
                        help="skip the onnx timing and the time table")
    parser.add_argument("--json", help="write the figures to this JSON file")
    parser.add_argument("--sensors", default=",".join(SENSORS),
                        help="the sensors measured (default: both)")
    parser.add_argument("--method", default="classical", choices=("classical", "learned"),
                        help="the segmentation measured (learned: models/markings_unet.onnx)")
    parser.add_argument("--randomized", action="store_true",
                        help="randomized scenes (random_scene_params: layouts, standards, "
                             "surfaces, sensors drawn per seed; 40 × 40 m)")
    args = parser.parse_args()
    SENSORS[:] = args.sensors.split(",")
    global RANDOMIZED, METHOD
    RANDOMIZED = args.randomized
    METHOD = args.method
    return args


# ---------------------------------------------------------------- inputs

def _scene(seed, cell, cache):
    """A cached scene folder with ortho.tif, intensity.tif and the truth."""
    from semantic_registration.core.rasterize import rasterize_pointcloud
    from semantic_registration.core.synthetic.scene import (SceneParams, generate_scene,
                                                            random_scene_params)

    kind = "rand" if RANDOMIZED else "scene"
    folder = os.path.join(cache, f"{kind}_{seed}_{round(cell * 1000)}mm")
    intensity = os.path.join(folder, "intensity.tif")
    if not os.path.exists(intensity):
        params = random_scene_params(seed, cell=cell, density=1500) if RANDOMIZED else \
            SceneParams(seed=seed, length=80, cell=cell, density=1500)
        paths = generate_scene(folder, params)
        rasterize_pointcloud([paths["pointcloud"]], intensity, reference=paths["ortho"])
    return folder


# ---------------------------------------------------------------- measurements

def _evaluate(folder, sensor):
    from semantic_registration.core.raster_io import open_raster, raster_grid
    from semantic_registration.core.segment import segment_markings
    from semantic_registration.core.segment.source import open_source
    from semantic_registration.core.synthetic.truth import UNCLASSED, truth_raster

    raster = os.path.join(folder, f"{sensor}.tif")
    out = os.path.join(folder, f"semantic_{sensor}_{METHOD}.tif")
    start = time.perf_counter()
    segment_markings(raster, out, os.path.join(folder, f"markings_{sensor}_{METHOD}.gpkg"),
                     method=METHOD, sensor=sensor)
    seconds = time.perf_counter() - start
    source = open_source(raster)
    grid = source.grid
    _, valid = source.read(0, 0, grid.width, grid.height)
    pred = open_raster(out).ReadAsArray()
    truth, hidden, layout, scene = truth_raster(folder, raster_grid(out), sensor)
    seen = valid if hidden is None else valid & ~hidden
    stats = {"inter": np.zeros(14), "union": np.zeros(14), "truth": np.zeros(14)}
    for c in range(1, 14):
        t, p = (truth == c) & seen, (pred == c) & seen & (truth != UNCLASSED)
        stats["inter"][c] += (t & p).sum()
        stats["union"][c] += (t | p).sum()
        stats["truth"][c] += t.sum()
    fp = (pred > 0) & (truth == 0) & valid
    edge = cv2.distanceTransform((truth == 0).astype(np.uint8), cv2.DIST_L2, 3) * grid.dx
    # a pixel fat is a pixel fat, whatever the cell
    band = max(EDGE_BAND, EDGE_PIXELS * grid.dx)
    stats["fp"] = {"marking edges": float((fp & (edge <= band)).sum()),
                   **_fp_by_place(fp & (edge > band), grid, layout, scene, sensor)}
    stats["unclassed"] = float(((pred > 0) & (truth == UNCLASSED) & valid).sum())
    stats["family"] = scene.get("style", {}).get("markings", {}).get("family", "taiwan")
    stats["marking"] = float(((truth > 0) & (truth != UNCLASSED) & seen).sum())
    stats["cell_area"] = grid.dx * grid.dy
    return stats, seconds, grid.width * grid.height / 1e6


def _fp_by_place(fp, grid, layout, scene, sensor):
    """False-positive pixels split by where they fall: cars, shadows, kerbs, elsewhere."""
    from shapely import affinity

    from semantic_registration.core.geom_raster import burn
    from semantic_registration.core.synthetic.ortho import shadow_area
    from semantic_registration.core.synthetic.truth import misalignment_coeffs

    cars = layout.ortho_cars if sensor == "ortho" else layout.lidar_cars
    places = {"cars": [c.footprint().buffer(0.3) for c in cars],
              "kerbs": [layout.carriageway.boundary.buffer(KERB_BAND)]}
    if sensor == "ortho":
        shade = shadow_area(layout, scene["params"]["seed"])
        places["shadow edges"] = [shade.boundary.buffer(0.2)]
    else:
        coeffs = misalignment_coeffs(scene)
        places = {k: [affinity.affine_transform(g, coeffs) for g in v]
                  for k, v in places.items()}
    out, left = {}, fp.copy()
    for name, geoms in places.items():
        inside = burn(grid, [(g, 1) for g in geoms]) > 0
        out[name] = float((left & inside).sum())
        left &= ~inside
    out["elsewhere"] = float(left.sum())
    return out


def _summary(runs):
    """Per class: median and 10th percentile of the per-scene IoU (scenes with enough truth),
    the pooled IoU and the visible truth area; plus the false-positive shares."""
    from semantic_registration.core.classes import CLASSES

    classes = {}
    for c in CLASSES:
        area = [r["truth"][c.id] * r["cell_area"] for r in runs]
        ious = [r["inter"][c.id] / r["union"][c.id] for r, a in zip(runs, area)
                if a >= MIN_TRUTH]
        union = sum(r["union"][c.id] for r in runs)
        classes[c.name] = {
            "scenes": len(ious), "area": round(float(sum(area)), 1),
            "median": float(np.median(ious)) if ious else None,
            "p10": float(np.percentile(ious, 10)) if ious else None,
            "pooled": float(sum(r["inter"][c.id] for r in runs) / union)
            if ious and union else None}
    marking = sum(r["marking"] for r in runs)
    fp = {}
    for r in runs:
        for k, v in r["fp"].items():
            fp[k] = fp.get(k, 0.0) + v
    fp = {k: v / max(marking, 1.0) for k, v in fp.items()}
    families = sorted({r["family"] for r in runs})
    return {"classes": classes, "fp": fp,
            "background": sum(v for k, v in fp.items() if k != "marking edges"),
            "unclassed": sum(r["unclassed"] for r in runs) / max(marking, 1.0),
            "families": {f: _goal_medians([r for r in runs if r["family"] == f])
                         for f in families} if len(families) > 1 else {}}


def _goal_medians(runs):
    """{class: (median IoU, scenes)} of the goal classes over `runs`."""
    out = {}
    for name in GOALS:
        from semantic_registration.core.classes import class_id
        c = class_id(name)
        ious = [r["inter"][c] / r["union"][c] for r in runs
                if r["truth"][c] * r["cell_area"] >= MIN_TRUTH]
        if ious:
            out[name] = (float(np.median(ious)), len(ious))
    return out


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
    for method in ("classical", "learned", "onnx"):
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

def _print_iou(summary, cell, split, seeds):
    from semantic_registration.core.classes import CLASSES

    print(f"\nper-class IoU at {cell * 100:g} cm cells, classical, {split} seeds "
          f"{','.join(map(str, seeds))}: median / 10th percentile over scenes with at least "
          f"{MIN_TRUTH} m² (n), pooled; '!' marks a missed goal")
    print(f"  {'class':28s} " + " ".join(f"{s:>23s}" for s in SENSORS) + "   goal (median, p10)")
    for c in CLASSES:
        cells = [_cell(summary[sensor]["classes"][c.name], GOALS.get(c.name))
                 for sensor in SENSORS]
        goal = GOALS.get(c.name)
        text = "" if not goal else f"≥ {goal[0]:.1f}" + (f", ≥ {goal[1]:.1f}" if goal[1] else "")
        print(f"  {c.name:28s} " + " ".join(f"{v:>23s}" for v in cells) + f"   {text}")


def _cell(stats, goal):
    """'median / p10 (n) pooled' of one class and sensor, '!' after a missed goal."""
    if stats["median"] is None:
        return "-"
    miss = goal and (stats["median"] < goal[0] or (goal[1] and stats["p10"] < goal[1]))
    return (f"{stats['median']:.2f} / {stats['p10']:.2f} ({stats['scenes']}) "
            f"{stats['pooled']:.2f}{'!' if miss else ' '}")


def _print_fp(summary):
    print(f"  false positives, share of the visible marking area (background goal < "
          f"{FP_GOAL:.0%}):")
    for sensor in SENSORS:
        fp = summary[sensor]["fp"]
        parts = ", ".join(f"{k} {v:.1%}" for k, v in fp.items())
        background = summary[sensor]["background"]
        print(f"    {sensor:9s} {sum(fp.values()):6.1%}  background {background:5.1%}"
              f"{'!' if background >= FP_GOAL else ' '} ({parts}); on paint of no class "
              f"{summary[sensor]['unclassed']:.1%}")
    for sensor in SENSORS:
        for family, medians in summary[sensor]["families"].items():
            text = ", ".join(f"{k} {v[0]:.2f} ({v[1]})" for k, v in medians.items())
            print(f"    {sensor:9s} {family:15s} median IoU: {text}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        _run_child(*sys.argv[2:6])
    else:
        main()
