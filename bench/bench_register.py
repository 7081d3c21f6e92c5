"""Benchmark of the full run: time and peak memory of `semreg:register` per stage on a
synthetic scene of about 10 M points, and the accuracy it reaches.

    .venv/bin/python bench/bench_register.py [--seed 7] [--length 160] [--density 4000]
    .venv/bin/python bench/bench_register.py --determinism   # two runs on one small scene

The scene (core/synthetic/scene.py, cached under --cache) is registered by
`scripts/semreg-process --json run semreg:register` in a subprocess, with the demo's parameters
(control points, registered LAZ written). Stage times are the run manifest's. Memory: the
resident set of the process tree is sampled every 0.2 s from /proc (VmRSS summed over the tree,
and the main process's high-water mark VmHWM); a sample belongs to the stage whose time window
holds it. Windows are placed from the manifest's durations, anchored at the time the product a
stage writes last was renamed into place (its ctime: intensity.tif for rasterize, ...); match
and filter, which write nothing, follow the stage before them, and estimate starts when the
match layers are written. Time outside every window is start-up, writing layers between
stages, and exit. A stage's peak is its largest sample, or the high-water mark when that rose
during the stage (exact even for spikes shorter than the sampling period).

--determinism runs the register twice on the same small scene and compares the transforms'
coefficients and the kept-match counts.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import threading
import time

from register_call import command, register_params

CACHE = "/tmp/semreg-bench-register"
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PERIOD = 0.2
# stage → the products it writes last (their latest mtime is the stage's end)
END_FILES = {"rasterize": ["intensity.tif"],
             "segment_ortho": ["ortho_semantic.tif", "ortho_markings.gpkg"],
             "segment_intensity": ["intensity_semantic.tif", "intensity_markings.gpkg"],
             "assess": ["report.html", "report.json", "report.csv", "control_residuals.gpkg"],
             "apply": ["registered"]}
# stage → the products written just before it starts
START_FILES = {"estimate": ["matches_all.gpkg", "matches_kept.gpkg", "matches_rejected.gpkg"]}


def main():
    args = _args()
    if args.determinism:
        return _determinism(args)
    scene = _scene(args.cache, args.seed, args.length, args.density)
    n = _point_count(scene)
    print(f"scene: seed {args.seed}, {args.length:g} m, {args.density:g} pts/m², "
          f"{n / 1e6:.2f} M points ({scene})")
    run = os.path.join(args.cache, "run")
    load = os.getloadavg()[0]
    samples, wall = _register(scene, run)
    print(f"load average (1 min) before the run {load:.1f}, after {os.getloadavg()[0]:.1f}")
    manifest = json.load(open(os.path.join(run, "run_manifest.json")))
    windows = _windows(manifest["timings_s"], run)
    _print_table(windows, samples, wall, n)
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    from demo_summary import main as summary

    summary(scene, run)
    kept = manifest["stages"]["filter"]["kept"]
    print(f"kept matches {kept}, match RMSE {manifest['residuals']['rmse_2d'] * 100:.1f} cm")


def _args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--length", type=float, default=160.0, help="metres of road")
    parser.add_argument("--density", type=float, default=4000.0, help="MLS points per m²")
    parser.add_argument("--cache", default=CACHE, help="folder for scenes and runs")
    parser.add_argument("--determinism", action="store_true",
                        help="register twice on a small scene (seed 3, 40 m) and compare")
    return parser.parse_args()


# ---------------------------------------------------------------- inputs

def _scene(cache, seed, length, density):
    """A cached scene folder (generated once per seed, length and density)."""
    from semantic_registration.core.synthetic.scene import SceneParams, generate_scene

    folder = os.path.join(cache, f"scene_s{seed}_l{length:g}_d{density:g}")
    if not os.path.exists(os.path.join(folder, "scene.json")):
        generate_scene(folder, SceneParams(seed=seed, length=length, density=density))
    return folder


def _point_count(scene):
    import laspy

    with laspy.open(os.path.join(scene, "pointcloud.laz")) as reader:
        return reader.header.point_count


# ---------------------------------------------------------------- the run

def _register(scene, run):
    """Run semreg:register in a subprocess; (memory samples, wall seconds of the process)."""
    shutil.rmtree(run, ignore_errors=True)
    cmd = command("semreg:register", register_params(scene, run))
    start = time.time()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    samples = []
    sampler = threading.Thread(target=_sample, args=(proc, samples), daemon=True)
    sampler.start()
    out, err = proc.communicate()
    wall = time.time() - start
    sampler.join()
    if proc.returncode:
        sys.exit(f"semreg:register failed ({proc.returncode}):\n{err[-3000:]}")
    return samples, wall


def _sample(proc, samples):
    """(time, RSS of the tree in MB, VmHWM of the main process in MB) every PERIOD s."""
    while proc.poll() is None:
        tree = _tree(proc.pid)
        rss = sum(_status(pid, "VmRSS") for pid in tree)
        samples.append((time.time(), rss, _status(proc.pid, "VmHWM")))
        time.sleep(PERIOD)


def _tree(root):
    """The pid and its descendants, from /proc/*/stat."""
    parent = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as fh:
                    # the command may hold spaces and parentheses: split after the last ')'
                    parent[int(name)] = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    tree, todo = [], [root]
    while todo:
        pid = todo.pop()
        tree.append(pid)
        todo += [c for c, p in parent.items() if p == pid]
    return tree


def _status(pid, key):
    """A /proc/<pid>/status memory figure in MB (0 when the process is gone)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def _windows(timings, run):
    """{stage: (start, end)} in wall-clock time: a stage with an end file ends when the last of
    them was renamed into place, one with a start file starts then, the others follow the
    stage before them."""
    windows, end = {}, None
    for stage, seconds in timings.items():
        if stage in END_FILES:
            end = max(_renamed_at(os.path.join(run, f)) for f in END_FILES[stage])
        else:
            if stage in START_FILES:
                end = max(_renamed_at(os.path.join(run, f)) for f in START_FILES[stage])
            end += seconds
        windows[stage] = (end - seconds, end)
    return windows


def _renamed_at(path):
    """ctime: a rename sets it, and every product is written under a temporary name first."""
    if os.path.isdir(path):
        return max(_renamed_at(os.path.join(path, f)) for f in os.listdir(path))
    return os.stat(path).st_ctime


# ---------------------------------------------------------------- the table

def _print_table(windows, samples, wall, n):
    """Seconds, peak RSS and its rise over the stage's start, per stage, then the whole run."""
    print(f"\n{'stage':20s} {'seconds':>8s} {'peak RSS MB':>12s} {'rise MB':>8s}")
    inside = set()
    for stage, (t0, t1) in windows.items():
        mine = [s for s in samples if t0 <= s[0] <= t1]
        inside.update(s[0] for s in mine)
        before = [s for s in samples if s[0] < t0] or [(t0, 0.0, 0.0)]
        peak = _peak(mine, before[-1][2])
        cells = (f"{peak:12.0f} {peak - before[-1][1]:8.0f}" if peak is not None
                 else f"{'-':>12s} {'-':>8s}")
        print(f"{stage:20s} {t1 - t0:8.1f} {cells}")
    staged = sum(t1 - t0 for t0, t1 in windows.values())
    other = [s for s in samples if s[0] not in inside]
    print(f"{'other (startup, I/O)':20s} {wall - staged:8.1f} "
          f"{max((s[1] for s in other), default=0):12.0f}")
    print(f"{'total':20s} {wall:8.1f} {max((s[2] for s in samples), default=0):12.0f}")
    print(f"{n / wall / 1e3:.0f} k points/s over the whole run ({n / 1e6:.2f} M points, "
          f"{os.cpu_count()} cores)")


def _peak(mine, hwm_before):
    """Largest sample of the stage, or the high-water mark when it rose during the stage
    (then it is the stage's own peak, however short); None without a sample."""
    if not mine:
        return None
    hwm = mine[-1][2]
    return max(max(s[1] for s in mine), hwm if hwm > hwm_before else 0.0)


# ---------------------------------------------------------------- determinism

def _determinism(args):
    scene = _scene(args.cache, 3, 40.0, args.density)
    print(f"scene: seed 3, 40 m, {_point_count(scene) / 1e6:.2f} M points")
    code = _code_mtime()
    results = []
    for i in (1, 2):
        run = os.path.join(args.cache, f"determinism_{i}")
        _register(scene, run)
        manifest = json.load(open(os.path.join(run, "run_manifest.json")))
        counts = manifest["stages"]["filter"]
        results.append((manifest["transform"], counts["total"], counts["kept"]))
    for key in "abcdef":
        a, b = results[0][0][key], results[1][0][key]
        print(f"  {key}: {a!r:>24} {b!r:>24}  diff {b - a:.3e}")
    print(f"  matches: {results[0][1]} vs {results[1][1]}; kept: {results[0][2]} vs "
          f"{results[1][2]}")
    same = results[0] == results[1]
    print("identical" if same else "DIFFERENT")
    if _code_mtime() != code:
        print("the plugin's code changed during the runs: run again before trusting this")


def _code_mtime():
    """The newest modification time of the engine's and the algorithms' sources."""
    return max(os.path.getmtime(os.path.join(d, f)) for part in ("core", "processing")
               for d, _, files in os.walk(os.path.join(ROOT, part)) for f in files
               if f.endswith(".py"))


if __name__ == "__main__":
    main()
