"""`register_corridor`: a whole drive, segment by segment, into one smooth correction.

The folder holds `corridor_manifest.json` (inputs, the plan, each segment's status and whether
it is finished), `segment_NNN/` (the chain's products and `segment.json`), `segments.json`
(per-segment transforms and verdicts), `corridor.json` (the correction, DESIGN.md's
contract), `corridor_shift.tif` (the same correction as a shift field per place) and
`corridor_report.html` (the drift plot and the segments). A rerun into the
same folder with the same inputs and segmentation reuses the plan and skips finished
segments (registered, or refused by the data: both are answers); what a killed run left
half-written (hidden `.*.part*` files) is cleared first.
"""
import contextlib
import glob
import json
import os
import time
from dataclasses import asdict, dataclass, field

from ..atomic import check_not_input, write_json
from ..errors import InputError, RefusedError
from ..pipeline import RegisterParams, _crs_name, ortho_grid   # the chain's own CRS rules
from ..progress import NO_PROGRESS
from ..rasterize.reproject import to_ortho
from .across import across_windows
from .adjust import MAX_JUMP, build_corridor
from .correction import write_corridor_json
from .engine import run_tasks
from .guide import GUIDED, guide_specs, merged
from .plan import Plan, plan_segments
from .plot import write_corridor_report
from .shift_field import check_settings as check_shift_settings, write_shift_field
from .task import RESULT, read_result, run_segment, segment_spec

FILES = {"manifest": "corridor_manifest.json", "corridor": "corridor.json",
         "segments": "segments.json", "report": "corridor_report.html",
         "shift_field": "corridor_shift.tif"}
FINISHED = ("ok", "refused")


@dataclass
class CorridorRunParams:
    segment_length: float = 40.0       # metres of path per segment
    margin: float = 4.0                # metres of ortho around a segment's points
    engine: str = "auto"               # auto (Dask if installed), dask, sequential
    workers: int = 0                   # local cluster size; 0: the machine's cores
    scheduler: str = ""                # address of an existing Dask scheduler
    accept_doubtful: bool = False
    max_jump: float = MAX_JUMP
    shift_cell: float = 1.0            # metres per cell of the shift field
    shift_buffer: float = 30.0         # metres either side of the track it covers
    register: RegisterParams = field(default_factory=lambda: RegisterParams(max_rotation=5.0))


def register_corridor(ortho, pointclouds, folder, params=None, progress=NO_PROGRESS, log=None):
    """Register a drive piece by piece; returns (paths, manifest). `log(line)` hears of each
    segment as it finishes."""
    params = params or CorridorRunParams()
    pointclouds = [os.fspath(p) for p in pointclouds]
    if not pointclouds:
        raise InputError("no point cloud given; pass the drive's LAS/LAZ tiles")
    grid = ortho_grid(ortho)
    check_shift_settings(params.shift_cell, params.shift_buffer)
    reprojection = to_ortho(pointclouds, grid.crs_wkt, params.register.crs)
    for name in FILES.values():
        check_not_input(os.path.join(folder, name), [os.fspath(ortho), *pointclouds])
    os.makedirs(folder, exist_ok=True)
    _clear_partial(folder)
    paths = {k: os.path.join(folder, v) for k, v in FILES.items()}
    for key in ("corridor", "segments", "report", "shift_field"):   # none left from before
        if os.path.exists(paths[key]):
            os.remove(paths[key])
    start = time.perf_counter()
    manifest = _manifest_start(paths["manifest"], ortho, grid, pointclouds, params,
                               reprojection, progress.sub(0.0, 0.05))
    plan = Plan.from_dict(manifest["plan"])
    reg = {**asdict(params.register), "accept_doubtful": params.accept_doubtful}
    if not reprojection.identity:    # the segments' points are then written in the ortho's CRS
        reg["crs"] = None
    specs = [segment_spec(s, plan, ortho, folder, reg, params.margin, reprojection)
             for s in plan.segments]
    todo = [s for s in specs if not _finished(s["folder"])]
    manifest["skipped"] = len(specs) - len(todo)

    def record(result, book="segments"):
        manifest.setdefault(book, {})[result["index"]] = _entry(result)
        write_json(paths["manifest"], manifest, default=str)
        if log:
            log(_line(result, book == GUIDED))

    _, manifest["engine"] = run_tasks(run_segment, todo, params.engine, params.workers,
                                      params.scheduler, progress.sub(0.05, 0.85), record)
    results = [read_result(s["folder"]) or _missing(s, manifest) for s in specs]
    crs = _crs_name(grid.crs_wkt)
    results = _second_try(results, specs, plan, crs, params, manifest,
                          progress.sub(0.85, 0.94), record)
    results = _across_the_road(results, plan, crs, params, progress.sub(0.94, 0.96))
    write_json(paths["segments"], results, default=str)
    corridor = _corridor(results, plan, crs, params)
    write_corridor_json(paths["corridor"], corridor)
    write_shift_field(paths["shift_field"], corridor, params.shift_cell, params.shift_buffer,
                      progress.sub(0.96, 0.99))
    write_corridor_report(paths["report"], corridor, results)
    manifest.update(corridor=paths["corridor"], shift_field=paths["shift_field"],
                    flagged=corridor.extra["flagged_segments"],
                    seconds=round(time.perf_counter() - start, 2))
    write_json(paths["manifest"], manifest, default=str)
    progress.set(1.0)
    return paths, manifest


def _second_try(results, specs, plan, crs, params, manifest, progress, record):
    """The results after the guided second try (core/corridor/guide.py) of the segments
    their verification refused between trusted neighbours."""
    try:
        first = _corridor(results, plan, crs, params)
    except RefusedError:         # nothing trusted to guide by: build_corridor says so later
        return results
    second = guide_specs(results, specs, first)
    # a second try answers for its guide, which first tries run again since may have moved
    todo = [s for s in second if not _finished(s["folder"])
            or read_result(s["folder"]).get("guide") != s["guide"]]
    for spec in todo:      # an answer to another guide must not stand in for a failed task
        with contextlib.suppress(FileNotFoundError):
            os.remove(os.path.join(spec["folder"], RESULT))
    manifest["guided_skipped"] = len(second) - len(todo)
    run_tasks(run_segment, todo, params.engine, params.workers, params.scheduler, progress,
              lambda result: record(result, GUIDED))
    return merged(results, [read_result(s["folder"]) or _missing(s, manifest, GUIDED)
                            for s in second])


def _across_the_road(results, plan, crs, params, progress):
    """The results, each untrusted segment near trusted ones with its windows across the
    road under their correction (core/corridor/across.py) as `across_windows`."""
    try:
        trusted = _corridor(results, plan, crs, params)
    except RefusedError:
        return results
    found = across_windows(results, trusted, plan.track, progress)
    return [{**r, "across_windows": found[r["index"]]} if r["index"] in found else r
            for r in results]


def _corridor(results, plan, crs, params):
    return build_corridor(results, crs, plan.parameter, plan.path, plan.track,
                          params.accept_doubtful, params.max_jump)


def _manifest_start(path, ortho, grid, pointclouds, params, reprojection, progress):
    """The manifest of this run: the previous one's plan and segments when nothing that
    shapes them changed, else a new plan. The ortho counts by its grid: GDAL keeps computed
    statistics inside a VRT, so its bytes change when it is only read."""
    inputs = [{"path": os.fspath(ortho), "grid": list(grid.geotransform)
               + [grid.width, grid.height]}]
    inputs += [{"path": p, "bytes": os.path.getsize(p), "mtime": os.path.getmtime(p)}
               for p in pointclouds]
    shape = {"segment_length": params.segment_length, "margin": params.margin,
             "register": asdict(params.register), "accept_doubtful": params.accept_doubtful}
    old = _read(path)
    # a plan written before plans carried the drive's track cannot give the shift field
    if old and old.get("inputs") == inputs and old.get("shape") == shape \
            and old["plan"].get("track"):
        return old
    _forget_segments(os.path.dirname(path))
    plan = plan_segments(pointclouds, params.segment_length, progress, reprojection)
    return {"inputs": inputs, "shape": shape, "plan": plan.to_dict(),
            "segments": {s.index: {"status": "pending", "finished": False}
                         for s in plan.segments}}


def _read(path):
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError):
        return None
    for book in ("segments", GUIDED):
        doc[book] = {int(k): v for k, v in doc.get(book, {}).items()}
    return doc


def _forget_segments(folder):
    """Results of another plan must not pass for finished segments of this one."""
    for pattern in (("segment_*", "segment.json"), ("segment_*", GUIDED, "segment.json")):
        for result in glob.glob(os.path.join(folder, *pattern)):
            os.remove(result)


def _finished(seg_folder):
    result = read_result(seg_folder)
    if result is None or result.get("status") not in FINISHED:
        return False
    # a registered segment from before the joint adjustment lacks its paint windows
    return result["status"] != "ok" or "windows" in result


def _entry(result):
    keys = ("status", "verdict", "reason", "points", "centre", "kept", "seconds",
            "peak_rss_mb")
    return {**{k: result.get(k) for k in keys}, "finished": result.get("status") in FINISHED}


def _line(result, second_try=False):
    """One line on a finished segment, for the user."""
    again = " (second try, guided by its neighbours)" if second_try else ""
    head = (f"segment {result['index']}{again}: {result.get('status')}, verdict "
            f"{result.get('verdict')}")
    if result.get("status") == "ok":
        return f"{head}, {result.get('kept')} kept matches, {result.get('seconds')} s"
    return f"{head}: {str(result.get('reason', ''))[:300]}"


def _missing(spec, manifest, book="segments"):
    """A segment without a result file: its task failed twice (the manifest says why)."""
    seg = spec["segment"]
    entry = manifest.get(book, {}).get(seg["index"], {})
    guide = {"guide": spec["guide"]} if spec.get("guide") else {}
    return {"index": seg["index"], "lo": seg["lo"], "hi": seg["hi"], "folder": spec["folder"],
            "status": entry.get("status", "error"), "verdict": "error",
            "reason": entry.get("reason", "no result"), **guide}


def _clear_partial(folder):
    """Hidden temporaries (core/atomic.py's `.name.XXXX.part.ext`) a killed run left."""
    for tmp in glob.glob(os.path.join(folder, "**", ".*.part*"), recursive=True):
        if os.path.isfile(tmp):
            os.remove(tmp)
