"""Benchmark of corridor registration: a drifting drive of a kilometre, registered segment by
segment on Dask with 1 and with 2 workers, its accuracy against the truth, and the memory of
a worker at two drive lengths.

    .venv/bin/python bench/bench_corridor.py [--length 1000] [--density 1300] [--workers 1,2]
        [--half]        # also a drive of half the length, for the worker memory at both

The scene (core/synthetic/corridor.py: LAZ tiles, ortho tiles and a VRT, the true correction)
is cached under --cache. Each run calls core.corridor.run.register_corridor (the code path of
semreg:registercorridor) into a fresh folder. Accuracy: every point of the drive, corrected,
against the truth, over the whole drive and over the stretches whose centre lies within 50 m
of a trusted segment's knot ("near markings") or not ("flagged"). Memory per worker: the
largest resident high-water mark a worker process reported after a segment (getrusage).
"""
import argparse
import glob
import json
import os
import shutil
import time

CACHE = "/tmp/semreg-bench-corridor"
NEAR_M = 50.0


def main():
    args = _args()
    lengths = [args.length / 2, args.length] if args.half else [args.length]
    table = []
    for length in lengths:
        scene = _scene(args, length)
        n = json.load(open(os.path.join(os.path.dirname(scene["vrt"]), "corridor_scene.json"))
                      )["drive"]["points"]
        print(f"scene: {length:g} m, {n / 1e6:.2f} M points, {len(scene['laz'])} LAZ tiles")
        for workers in args.workers:
            row = _run(scene, length, workers, args)
            row["points_m"] = n / 1e6
            table.append(row)
    _print(table)


def _args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--length", type=float, default=1000.0)
    ap.add_argument("--density", type=float, default=1300.0)
    ap.add_argument("--cell", type=float, default=0.04)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bend-every", type=float, default=300.0,
                    help="metres of road per turn (0: a straight drive)")
    ap.add_argument("--workers", type=lambda s: [int(v) for v in s.split(",")], default=[1, 2])
    ap.add_argument("--segment", type=float, default=40.0)
    ap.add_argument("--half", action="store_true")
    ap.add_argument("--cache", default=CACHE)
    return ap.parse_args()


def _scene(args, length):
    from semantic_registration.core.synthetic.corridor import CorridorParams, generate_corridor

    folder = os.path.join(args.cache, f"scene_{args.seed}_{length:g}_{args.density:g}_"
                                      f"{args.cell:g}_bend{args.bend_every:g}")
    done = os.path.join(folder, "corridor_scene.json")
    if not os.path.exists(done):
        t = time.perf_counter()
        generate_corridor(folder, CorridorParams(seed=args.seed, length=length,
                                                 density=args.density, cell=args.cell,
                                                 bend_every=args.bend_every))
        print(f"scene made in {time.perf_counter() - t:.0f} s")
    return {"vrt": os.path.join(folder, "ortho.vrt"),
            "laz": sorted(glob.glob(os.path.join(folder, "laz", "*.laz"))),
            "truth": os.path.join(folder, "truth_corridor.json")}


def _run(scene, length, workers, args):
    from semantic_registration.core.corridor.correction import read_corridor_json
    from semantic_registration.core.corridor.run import CorridorRunParams, register_corridor

    folder = os.path.join(args.cache, f"run_{args.seed}_{length:g}_{workers}")
    shutil.rmtree(folder, ignore_errors=True)
    load = os.getloadavg()[0]
    t = time.perf_counter()
    paths, manifest = register_corridor(scene["vrt"], scene["laz"], folder, CorridorRunParams(
        segment_length=args.segment, engine="dask", workers=workers))
    wall = time.perf_counter() - t
    corridor = read_corridor_json(paths["corridor"])
    segs = manifest["segments"].values()
    row = {"length": length, "workers": workers, "wall_s": wall, "load_before": load,
           "segments": len(manifest["segments"]),
           "trusted": corridor.extra["trusted_segments"],
           "flagged": corridor.extra["flagged_segments"],
           "peak_worker_mb": max(s.get("peak_rss_mb") or 0 for s in segs)}
    row.update(_accuracy(scene, corridor))
    print(json.dumps(row, default=float))
    return row


def _accuracy(scene, corridor):
    from semantic_registration.core.corridor.correction import read_corridor_json
    from semantic_registration.core.synthetic.corridor_eval import corridor_errors
    from semantic_registration.core.synthetic.lidar import SPEED

    errors = corridor_errors(scene["laz"], read_corridor_json(scene["truth"]), corridor)
    trusted = [t for t, k in zip(corridor.at, corridor.knots) if not k["bridged"]]
    near, far = [], []
    for b in errors["bins"]:
        centre = (b["t0"] + b["t1"]) / 2
        close = any(abs(centre - t) * SPEED <= NEAR_M for t in trusted)
        (near if close else far).append(b)
    return {"rms_before": errors["rms_before"], "max_before": errors["max_before"],
            "rms_after": errors["rms_after"], "max_after": errors["max_after"],
            "near_rms_after": _rms(near), "near_max_after": max(b["max_after"] for b in near),
            "far_bins": [(b["t0"], b["rms_after"], b["max_after"]) for b in far]}


def _rms(bins):
    # bins hold RMS over similar point counts: their quadratic mean is near enough here
    return (sum(b["rms_after"] ** 2 for b in bins) / len(bins)) ** 0.5


def _print(table):
    print("\n| drive | points | workers | wall (s) | load before | segments (trusted) | "
          "peak per worker (MB) | RMS before | RMS after | near markings RMS / max |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in table:
        print(f"| {r['length']:g} m | {r['points_m']:.1f} M | {r['workers']} | "
              f"{r['wall_s']:.0f} | {r['load_before']:.1f} | {r['segments']} ({r['trusted']}) "
              f"| {r['peak_worker_mb']:.0f} | {r['rms_before'] * 100:.1f} cm | "
              f"{r['rms_after'] * 100:.1f} cm | {r['near_rms_after'] * 100:.1f} / "
              f"{r['near_max_after'] * 100:.1f} cm |")
    by_length = {}
    for r in table:
        by_length.setdefault(r["length"], {})[r["workers"]] = r["wall_s"]
    for length, walls in by_length.items():
        if 1 in walls and 2 in walls:
            print(f"{length:g} m: 1 → 2 workers speed-up {walls[1] / walls[2]:.2f}")
    for r in table:
        if r["far_bins"]:
            print(f"{r['length']:g} m, {r['workers']} worker(s): flagged stretches "
                  f"(t0 s, RMS m, max m): {[tuple(round(v, 3) for v in b) for b in r['far_bins']]}")


if __name__ == "__main__":
    main()
