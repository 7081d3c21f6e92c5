"""Benchmark of stage 1 (rasterize): throughput against plain LAZ decoding, peak memory, and
`gdal_grid -a linear` on the ground points for comparison.

    .venv/bin/python bench/bench_rasterize.py [--sizes 10,50] [--cell 0.05] [--cache DIR]

Drives come from the MLS simulator (core/synthetic/lidar.py, 3000 pts/m² beside the van) and
are cached under --cache. Every measured job runs in a fresh subprocess that reports its own
peak RSS, so runs do not share memory or warm caches of Python objects. gdal_grid is too slow
and too big for the whole drives (one Delaunay triangulation of all points), so it runs on two
stretches of the 10 M drive and its time is extrapolated linearly in ground points; the table
says so.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

CACHE = "/tmp/semreg-bench"
DENSITY = 3000.0           # pts/m² beside the van
POINTS_PER_METRE = 47_000  # what the simulator gives at that density (measured)
GDAL_SUBSETS = (500_000, 1_000_000)   # ground points for the gdal_grid runs


def main():
    args = _args()
    os.makedirs(args.cache, exist_ok=True)
    rows = []
    gdal_rows = _gdal_grid_runs(_drive(10, args.cache), args)
    for size in args.sizes:
        path = _drive(size, args.cache)
        decode = _child("decode", path)
        raster = _child("rasterize", path, str(args.cell),
                        os.path.join(args.cache, f"drive_{size}M.tif"))
        rows.append((size, decode, raster))
    _print_table(rows, gdal_rows, args.cell)


def _args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,50",
                        type=lambda s: [int(v) for v in s.split(",")],
                        help="drive sizes in millions of points")
    parser.add_argument("--cell", type=float, default=0.05, help="cell size, m")
    parser.add_argument("--cache", default=CACHE, help="folder for the generated drives")
    return parser.parse_args()


# ---------------------------------------------------------------- inputs

def _drive(millions, cache):
    """A cached simulated drive of about `millions` M points (LAZ)."""
    path = os.path.join(cache, f"drive_{millions}M.laz")
    if not os.path.exists(path):
        _child("simulate", path, str(millions))
    return path


def _simulate(path, millions):
    from semantic_registration.core.raster_io import crs_wkt
    from semantic_registration.core.synthetic.layout import make_layout
    from semantic_registration.core.synthetic.lidar import simulate_drive
    from semantic_registration.core.transform import Affine

    length = float(millions) * 1e6 / POINTS_PER_METRE
    layout = make_layout(seed=7, length=length)
    t = time.perf_counter()
    summary = simulate_drive(layout, path, Affine(), crs_wkt=crs_wkt("EPSG:3826"),
                             density=DENSITY, seed=7)
    return {"seconds": time.perf_counter() - t, "points": summary["points"],
            "length_m": length}


def _ground_stretch(path, n_ground, folder):
    """CSV + VRT of the first `n_ground` ground points along the drive (truth_class 2)."""
    import laspy

    csv = os.path.join(folder, f"ground_{n_ground}.csv")
    vrt = csv[:-4] + ".vrt"
    with laspy.open(path) as reader:
        chunk = next(reader.chunk_iterator(max(4 * n_ground, 1_000_000)))
    ground = np.asarray(chunk.truth_class) == 2
    x, y, i = np.asarray(chunk.x)[ground], np.asarray(chunk.y)[ground], chunk.intensity[ground]
    order = np.argsort(x)[:n_ground]          # the drive runs along x: a stretch of it
    x, y, i = x[order], y[order], i[order]
    with open(csv, "w") as f:
        f.write("x,y,intensity\n")
        np.savetxt(f, np.column_stack([x, y, i]), fmt=("%.3f", "%.3f", "%d"), delimiter=",")
    with open(vrt, "w") as f:
        f.write(f'<OGRVRTDataSource><OGRVRTLayer name="ground_{n_ground}">'
                f"<SrcDataSource>{csv}</SrcDataSource><GeometryType>wkbPoint</GeometryType>"
                '<GeometryField encoding="PointFromColumns" x="x" y="y" z="intensity"/>'
                "</OGRVRTLayer></OGRVRTDataSource>")
    return vrt, f"ground_{n_ground}", (x.min(), y.min(), x.max(), y.max())


def _gdal_grid_runs(path, args):
    runs = []
    for n in GDAL_SUBSETS:
        vrt, layer, (x0, y0, x1, y1) = _ground_stretch(path, n, args.cache)
        width, height = int(np.ceil((x1 - x0) / args.cell)), int(np.ceil((y1 - y0) / args.cell))
        out = os.path.join(args.cache, f"gdal_grid_{n}.tif")
        cmd = ["gdal_grid", "-q", "-a", "linear:nodata=-9999", "-ot", "Float32",
               "-l", layer, "-txe", str(x0), str(x0 + width * args.cell),
               "-tye", str(y0 + height * args.cell), str(y0), "-outsize", str(width),
               str(height), "-co", "TILED=YES", "-co", "COMPRESS=DEFLATE", vrt, out]
        result = _child("command", json.dumps(cmd))
        runs.append({"points": n, "cells": width * height, **result})
    return runs


# ---------------------------------------------------------------- measured jobs

def _decode(path):
    """What reading the file costs anyway: laspy decoding x, y, z, intensity in chunks."""
    import laspy

    n = 0
    with laspy.open(path) as reader:
        for chunk in reader.chunk_iterator(1_000_000):
            # np.asarray makes laspy scale the coordinates, as the stage does
            fields = [np.asarray(chunk[name]) for name in ("x", "y", "z", "intensity")]
            n += len(fields[0])
    return {"points": n}


def _rasterize(path, cell, output):
    from semantic_registration.core.rasterize import rasterize_pointcloud

    summary = rasterize_pointcloud([path], output, cell_size=float(cell))
    return {"points": summary["points_read"], "ground_points": summary["ground_points"],
            "cells": summary["cells"], "timings": summary["timings"],
            "filled": summary["filled_cells"], "with_data": summary["cells_with_data"]}


def _command(cmd_json):
    """Run an outside program; its own peak RSS is the children's."""
    subprocess.run(json.loads(cmd_json), check=True)
    return {"rss_child_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}


JOBS = {"simulate": _simulate, "decode": _decode, "rasterize": _rasterize,
        "command": _command}


def _child(job, *args):
    """Run a job in a fresh interpreter; it prints its result, time and peak RSS as JSON."""
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", job, *args],
                         capture_output=True, text=True)
    if out.returncode:
        raise RuntimeError(f"bench job {job} {args} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _run_child(job, args):
    t = time.perf_counter()
    result = JOBS[job](*args)
    result["seconds"] = time.perf_counter() - t
    result["rss_mb"] = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                           result.pop("rss_child_mb", 0.0))
    print(json.dumps(result))


# ---------------------------------------------------------------- report

def _print_table(rows, gdal_rows, cell):
    print(f"\nStage 1 rasterize, simulated MLS drives, cell {cell} m, CSF + TIN + max filter "
          f"(defaults), {os.cpu_count()} cores\n")
    head = f"{'job':<34}{'points':>12}{'seconds':>10}{'Mpts/s':>9}{'× decode':>10}{'RSS MB':>9}"
    print(head)
    print("-" * len(head))
    for size, decode, raster in rows:
        n = decode["points"]
        for name, r in (("decode (laspy, x y z i)", decode), ("rasterize_pointcloud", raster)):
            print(f"{name + f' {size}M':<34}{n:>12,}{r['seconds']:>10.1f}"
                  f"{n / r['seconds'] / 1e6:>9.2f}{r['seconds'] / decode['seconds']:>10.2f}"
                  f"{r['rss_mb']:>9.0f}")
        t = raster["timings"]
        print(f"{'':<4}split: read+tile {t['read']:.1f} s, ground {t['ground']:.1f}, binning "
              f"{t['binning']:.1f}, TIN fill {t['fill']:.1f}, write {t['write']:.1f}; "
              f"{raster['cells'] / 1e6:.0f} M cells, {raster['with_data'] / 1e6:.1f} M with "
              f"points, {raster['filled'] / 1e6:.1f} M filled")
    for r in gdal_rows:
        print(f"{'gdal_grid -a linear (ground only)':<34}{r['points']:>12,}{r['seconds']:>10.1f}"
              f"{r['points'] / r['seconds'] / 1e6:>9.2f}{'':>10}{r['rss_mb']:>9.0f}")
    (n0, t0), (n1, t1) = ((r["points"], r["seconds"]) for r in gdal_rows)
    slope = (t1 - t0) / (n1 - n0)
    for size, _, raster in rows:
        g = raster["ground_points"]
        print(f"{f'gdal_grid, extrapolated {size}M':<34}{g:>12,}{t0 + slope * (g - n0):>10.0f}"
              f"{'':>9}{'':>10}{'':>9}   (linear in ground points from the two runs)")
    if len(rows) >= 2:
        (s0, _, r0), (s1, _, r1) = rows[0], rows[-1]
        print(f"\npeak RSS grows {r1['rss_mb'] / r0['rss_mb']:.2f}× for {s1 / s0:.0f}× the "
              "points")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _run_child(sys.argv[2], sys.argv[3:])
    else:
        main()
