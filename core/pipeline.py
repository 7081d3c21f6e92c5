"""`register`: the whole chain, ortho + point clouds → transform, every product in one folder.

Each stage writes ordinary files that the stage algorithms also read, so a run can be picked up
or redone stage by stage. The run manifest records inputs, parameters, versions, model hashes
and timings per stage. Before the transform is written it is verified against all the
markings of the overlap (core/verify.py): a `failed` verdict, or a `doubtful` one unless the
user accepts it, ends the run with the reasons and leaves no transform.json.

Work follows the point cloud's footprint: every stage reads only the ortho window the point
clouds can lie on (their bounds turned and shifted as far as the prior allows), so a drive in
a city mosaic costs what the drive costs, not what the mosaic does. Point clouds in another
CRS than the ortho are moved into the ortho's with PROJ as they are read
(core/rasterize/reproject.py): the transform maps their coordinates in the ortho's CRS, and
the registered copies are written in it.
"""
import math
import os
import platform
import tempfile
import time
from dataclasses import asdict, dataclass

from osgeo import gdal

from .apply import apply_to_las, registered_name
from .assess import run_assessment
from .atomic import check_not_input, write_json
from .controlpoints import ControlPoint
from .errors import CrsError, InputError, RefusedError
from .decide import MIN_MATCHES, decide
from .estimate import estimate_outputs
from .filter import POOR_ANCHORS, filter_matches, require_matches
from .match.overlap import EDGE_MARGIN, align_overlap, search_box
from .match.stage import match_features
from .matches import write_matches
from .progress import NO_PROGRESS
from .raster_io import raster_grid
from .rasterize.reproject import to_ortho
from .rasterize.stage import rasterize_pointcloud
from .segment.stage import segment_markings
from .verify import require_accepted

FILES = {"intensity": "intensity.tif", "ortho_semantic": "ortho_semantic.tif",
         "ortho_markings": "ortho_markings.gpkg", "intensity_semantic": "intensity_semantic.tif",
         "intensity_markings": "intensity_markings.gpkg", "matches": "matches_all.gpkg",
         "kept": "matches_kept.gpkg", "rejected": "matches_rejected.gpkg",
         "transform": "transform.json", "points": "matches_kept.points",
         "residuals": "residuals.gpkg", "report": "report.html", "report_json": "report.json",
         "report_csv": "report.csv", "assess_residuals": "control_residuals.gpkg",
         "verification": "verification.json", "manifest": "run_manifest.json"}
WINDOW_PAD = 2.0    # metres of ortho beyond where the points can lie: the segmentation's context


@dataclass
class RegisterParams:
    cell_size: float = None            # default: the ortho's pixel size
    crs: str = None                    # the point clouds' CRS, when their files lack it
    ground: str = "csf"
    segmentation: str = "classical"    # "onnx" with models below, or "learned" (shipped)
    ortho_model: str = None
    intensity_model: str = None
    class_map: str = None
    method: str = "xfeat_lighterglue"
    match_on: str = "semantic"
    window: int = 1024
    max_offset: float = 3.0            # at the centre of the point cloud's data
    max_rotation: float = 30.0         # about that centre
    drop_poor: bool = False
    ransac_threshold: float = None     # default: 5 cells
    model: str = "auto"
    refine: bool = True                # dense sub-pixel refinement on the semantic rasters
    accept_doubtful: bool = False      # keep a transform the verification doubts
    control_points: list = None        # ControlPoint objects to assess on
    write_registered: bool = False


def register(ortho, pointclouds, folder, params=None, progress=NO_PROGRESS):
    """Run every stage; returns (paths of the products, run manifest).

    Raises RefusedError when the data do not support a transform (too few markings, too few
    matches, or a verification that failed or, unless accepted, doubted it)."""
    params = params or RegisterParams()
    pointclouds = [os.fspath(p) for p in pointclouds]
    if not pointclouds:
        raise InputError("no point cloud given; pass one or more LAS/LAZ files")
    grid = ortho_grid(ortho)
    reprojection = to_ortho(pointclouds, grid.crs_wkt, params.crs)
    _make_folder(folder)
    with tempfile.TemporaryDirectory(prefix="semreg-window-") as scratch:
        window = ortho_window(ortho, grid, reprojection.bounds(reprojection.source_bounds),
                              params, scratch)
        return _register(ortho, window, grid, pointclouds, folder, params, progress,
                         _crs_name(reprojection.source_wkt))


def ortho_grid(ortho):
    """The ortho's Grid; CrsError when it has no CRS (nothing could be registered onto it)."""
    grid = raster_grid(ortho)
    if not grid.crs_wkt:
        raise CrsError(f"the ortho {ortho} has no CRS; assign it one (QGIS: Layer Properties "
                       "› Source › Assigned CRS, then export; or gdal_edit.py -a_srs "
                       "EPSG:xxxx) and run again")
    return grid


def ortho_window(ortho, grid, footprint, params, scratch):
    """The ortho as the stages read it: a VRT (in `scratch`) of only the pixels the point
    clouds can lie on — their `footprint` (header bounds, in the ortho's CRS) turned by up to
    MAX_ROTATION and shifted by up to MAX_OFFSET (and as far past it as the alignment looks
    when its best reaches the prior's edge), plus WINDOW_PAD — or the ortho itself when
    that is all of it or none of it (the rasterize stage then says there is no overlap)."""
    xmin, ymin, xmax, ymax = footprint
    half = ((xmax - xmin) / 2, (ymax - ymin) / 2)
    box = search_box(((xmin + xmax) / 2, (ymin + ymax) / 2), half, math.hypot(*half),
                     params.max_rotation, params.max_offset * (1 + EDGE_MARGIN) + WINDOW_PAD)
    window = grid.pixel_window(box)
    if window is None or window == (0, 0, grid.width, grid.height):
        return os.fspath(ortho)
    out = os.path.join(scratch, "ortho_window.vrt")
    gdal.Translate(out, os.path.abspath(ortho), format="VRT", srcWin=list(window))
    return out


def _register(ortho, window, ortho_grid, pointclouds, folder, params, progress,
              pointcloud_crs):
    paths = {k: os.path.join(folder, v) for k, v in FILES.items()}
    for out in paths.values():
        check_not_input(out, [ortho, *pointclouds])
    _remove(paths["transform"], paths["verification"], paths["manifest"])   # none stale
    run = _Run(progress)
    run.summaries["ortho_window"] = _window_summary(window, ortho_grid)
    run.pointcloud_crs = pointcloud_crs
    try:
        return _stages(ortho, window, ortho_grid, pointclouds, folder, params, paths, run,
                       progress)
    except RefusedError as exc:
        # a refused run says why in its manifest too, beside what it produced
        write_json(paths["manifest"], {**_manifest_head(ortho, pointclouds, params, run),
                                       "refused": str(exc)}, default=str)
        raise


def _window_summary(window, grid):
    """Which pixels of the ortho the run read: (col0, row0, cols, rows) of the whole."""
    g = raster_grid(window)
    col, row = grid.to_pixel(g.x0, g.y0)
    return {"pixels": [int(round(float(col))), int(round(float(row))), g.width, g.height],
            "of": [grid.width, grid.height], "bounds": list(g.bounds)}


def _stages(ortho, window, ortho_grid, pointclouds, folder, params, paths, run, progress):
    """Every stage on the ortho `window` (the stages' reference); `ortho` names the input."""
    cell = params.cell_size or ortho_grid.dx
    threshold = params.ransac_threshold or 5 * cell
    run.stage("rasterize", 0.33, lambda p: rasterize_pointcloud(
        pointclouds, paths["intensity"], reference=window, cell_size=params.cell_size,
        crs=params.crs, ground=params.ground, reproject=True, progress=p))
    run.stage("segment_ortho", 0.12, lambda p: segment_markings(
        window, paths["ortho_semantic"], paths["ortho_markings"], method=params.segmentation,
        sensor="ortho", model=params.ortho_model, class_map=params.class_map, progress=p))
    run.stage("segment_intensity", 0.08, lambda p: segment_markings(
        paths["intensity"], paths["intensity_semantic"], paths["intensity_markings"],
        method=params.segmentation, sensor="intensity", model=params.intensity_model,
        class_map=params.class_map, progress=p))
    alignment = run.stage("align", 0.07, lambda p: _align(paths, params, cell, run, p))
    matches, match_summary = run.stage("match", 0.3, lambda p: match_features(
        window, paths["intensity"], reference_semantic=paths["ortho_semantic"],
        target_semantic=paths["intensity_semantic"], method=params.method,
        match_on=params.match_on, cell_size=cell, window=params.window,
        max_offset=params.max_offset, max_rotation=params.max_rotation,
        alignment=alignment, progress=p))
    run.summaries["match"] = match_summary
    result = run.stage("filter", 0.02, lambda p: filter_matches(
        matches, drop_classes=POOR_ANCHORS if params.drop_poor else (),
        max_offset=params.max_offset, max_rotation=params.max_rotation,
        centre=alignment.search.centre if alignment else None, threshold=threshold,
        model=params.model))
    matches.status = ["kept" if k else "rejected" for k in result.kept]
    matches.reason, matches.residual = result.reason, result.residual
    crs_wkt = ortho_grid.crs_wkt
    write_matches(paths["matches"], matches, crs_wkt)
    kept = matches.subset(result.kept)
    write_matches(paths["kept"], kept, crs_wkt)
    write_matches(paths["rejected"], matches.subset(~result.kept), crs_wkt)
    run.summaries["filter"] = result.counts
    semantic = (paths["ortho_semantic"], paths["intensity_semantic"])
    decision = decide(kept, alignment, semantic, model=params.model, refine=params.refine,
                      coverage=paths["intensity"], cell=cell,
                      too_few=_too_few(result), stage=run.stage)
    fit, refinement, verification = decision.fit, decision.refinement, decision.verification
    run.summaries["refine"] = refinement
    _require_verdict(verification, params, paths, fit)
    kept = decision.pairs
    crs = _crs_name(crs_wkt)
    doc = estimate_outputs(fit, kept, crs, crs_wkt, paths["transform"], paths["residuals"],
                           paths["points"], {"inputs": {"ortho": os.fspath(ortho),
                                                        "pointclouds": pointclouds},
                                             "pointcloud_crs": run.pointcloud_crs,
                                             "refinement": refinement,
                                             "verification": verification})
    points = _assessment_points(params.control_points, kept)
    _, assess_summary, _ = run.stage("assess", 0.01, lambda p: run_assessment(
        points, fit.transform, params.model, crs_wkt, paths["assess_residuals"],
        paths["report_json"], paths["report_csv"], paths["report"],
        {"assessed_on": "control points" if params.control_points else
         "kept matches" if verification["source"] == "matches" else "the refinement's windows",
         "verification": verification}))
    run.summaries["assess"] = assess_summary
    if params.write_registered:
        paths["registered"] = run.stage("apply", 0.05, lambda p: _apply_all(
            pointclouds, folder, fit.transform, crs_wkt, p))
    manifest = _manifest(ortho, pointclouds, params, run, doc, paths)
    write_json(paths["manifest"], manifest, default=str)
    progress.set(1.0)
    return paths, manifest


def _too_few(result):
    """The refusal the kept matches earn when too few to fit a transform, else None."""
    try:
        require_matches(result, MIN_MATCHES)
    except RefusedError as exc:
        return exc
    return None


def _align(paths, params, cell, run, progress):
    """The whole-overlap alignment, or None when matching the original rasters without
    markings to align on; a refusal names the sensor short of markings and what to try."""
    try:
        return align_overlap(paths["ortho_semantic"], paths["intensity_semantic"],
                             paths["intensity"], max_offset=params.max_offset,
                             max_rotation=params.max_rotation, cell=cell, progress=progress)
    except RefusedError as exc:
        if params.match_on == "original":
            return None
        raise RefusedError(f"{exc}. {_density(run.summaries.get('rasterize', {}), cell)} "
                           "Try: a denser point cloud or a larger cell (CELL_SIZE), so that "
                           "markings show in the intensity; a segmentation model trained on "
                           "your data (SEGMENTATION=onnx); matching the original rasters "
                           "(MATCH_ON=original), whose result the verification can then only "
                           "doubt; or control points picked by hand (the control-point "
                           "editor)") from None


def _density(summary, cell):
    """A sentence on the point cloud's ground density, from the rasterize summary."""
    cells = summary.get("cells_with_data")
    if not cells:
        return ""
    per_cell = summary["ground_points"] / cells
    return (f"The point cloud has {per_cell / cell ** 2:.0f} ground points per m² "
            f"({per_cell:.2f} per {cell:g} m cell) over {cells * cell ** 2:.0f} m².")


def _require_verdict(verification, params, paths, fit):
    """Write the verification (with the transform, for diagnosis), then stop the run unless
    the verdict is accepted."""
    write_json(paths["verification"], {**verification, "transform": fit.transform
                                       .to_dict(crs="", model=fit.model)}, default=str)
    require_accepted(verification, params.accept_doubtful,
                     f"; {paths['verification']} holds the details")


def _make_folder(folder):
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"the output folder {folder} is an existing file; choose a folder")
    os.makedirs(folder, exist_ok=True)


def _remove(*paths):
    for p in paths:
        if os.path.exists(p):
            os.remove(p)


class _Run:
    """Times the stages and hands each its share of the progress bar."""

    def __init__(self, progress):
        self.progress, self.done = progress, 0.0
        self.timings, self.summaries = {}, {}
        self.pointcloud_crs = None      # the point clouds' own CRS (they may be moved)

    def stage(self, name, share, fn):
        self.progress.check()
        t = time.perf_counter()
        out = fn(self.progress.sub(self.done, min(self.done + share, 1.0)))
        self.done = min(self.done + share, 1.0)
        self.timings[name] = round(time.perf_counter() - t, 3)
        if isinstance(out, dict) and name not in self.summaries:
            self.summaries[name] = out
        return out


def _assessment_points(control_points, kept):
    """The user's control points, or else the kept matches (as automatic control points)."""
    if control_points:
        return control_points
    return [ControlPoint(f"M{i + 1}", *kept.src[i], *kept.dst[i], True, "control", "auto")
            for i in range(len(kept))]


def _apply_all(pointclouds, folder, transform, crs_wkt, progress):
    outs = []
    for i, path in enumerate(pointclouds):
        out = registered_name(path, os.path.join(folder, "registered"), "_registered")
        os.makedirs(os.path.dirname(out), exist_ok=True)
        apply_to_las(path, out, transform, crs=crs_wkt,
                     progress=progress.sub(i / len(pointclouds), (i + 1) / len(pointclouds)))
        outs.append(out)
    return outs


def _crs_name(wkt):
    from osgeo import osr

    srs = osr.SpatialReference()
    if wkt:
        srs.ImportFromWkt(wkt)
        srs.AutoIdentifyEPSG()
    code = srs.GetAuthorityCode(None) if wkt else None
    return f"EPSG:{code}" if code else wkt


def _versions():
    import cv2
    import laspy
    import numpy
    from osgeo import gdal

    versions = {"python": platform.python_version(), "numpy": numpy.__version__,
                "gdal": gdal.__version__, "opencv": cv2.__version__, "laspy": laspy.__version__}
    try:
        import onnxruntime

        versions["onnxruntime"] = onnxruntime.__version__
    except ImportError:
        pass
    meta = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        "metadata.txt")
    with open(meta, encoding="utf-8") as fh:
        versions["semantic_registration"] = next(
            (ln.split("=", 1)[1].strip() for ln in fh if ln.startswith("version=")), "")
    return versions


def _manifest_head(ortho, pointclouds, params, run):
    files = [{"path": p, "bytes": os.path.getsize(p)} for p in [ortho, *pointclouds]]
    return {"inputs": files, "pointcloud_crs": run.pointcloud_crs,
            "parameters": asdict(params), "versions": _versions(),
            "models": run.summaries.get("match", {}).get("models", {}),
            "timings_s": run.timings, "stages": run.summaries}


def _manifest(ortho, pointclouds, params, run, doc, paths):
    return {**_manifest_head(ortho, pointclouds, params, run),
            "transform": {k: doc[k] for k in ("a", "b", "c", "d", "e", "f", "crs")},
            "residuals": doc["residuals"], "warnings": doc["warnings"],
            "verification": {k: doc["verification"][k] for k in ("verdict", "reasons")},
            "outputs": {k: v for k, v in paths.items() if k != "manifest"}}
