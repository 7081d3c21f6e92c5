"""The dock's plain parameters → the Processing calls of each stage, on the run folder's files.

Every stage reads and writes the fixed file names of core.pipeline.FILES inside the output
folder, so stages run one by one chain exactly like `semreg:register` does in one go, and a
stage can be redone after editing its inputs.
"""
import os

from qgis.core import QgsApplication
from qgis.PyQt.QtCore import QCoreApplication

from ..core.raster_io import raster_grid
from ..installer.literals import module_constants
from ..processing.base import MissingPackageAlgorithm
from ..processing.labels import option_key, option_label
from ..processing.styles import style_markings, style_matches, style_residuals
from .layers import (LayerSpec, style_candidates, style_intensity, style_semantic,
                     style_shift)
from .runner import Step

try:
    from ..core.corridor.run import FILES as CORRIDOR_FILES
    from ..core.pipeline import FILES
except ImportError:  # a package is missing: the dock still shows, and names what to install
    FILES = module_constants("core/pipeline.py", ["FILES"])["FILES"]
    CORRIDOR_FILES = module_constants("core/corridor/run.py", ["FILES"])["FILES"]


def tr(text):
    return QCoreApplication.translate("RegistrationDock", text)


# preset key → (label, matching method of semreg:matchfeatures / semreg:register)
PRESETS = {"fast": (tr("Fast (XFeat + LighterGlue)"), "xfeat_lighterglue"),
           "accurate": (tr("Accurate (ALIKED + LightGlue)"), "aliked_lightglue"),
           "classical": (tr("Classical (SIFT + FLANN)"), "sift_flann")}
STAGES = {"rasterize": tr("Rasterize"), "segment": tr("Segment"), "match": tr("Match"),
          "filter": tr("Filter"), "estimate": tr("Estimate"), "assess": tr("Assess")}
ALGORITHMS = {"rasterize": "semreg:rasterizepointcloud", "segment": "semreg:segmentmarkings",
              "match": "semreg:matchfeatures", "filter": "semreg:filtermatches",
              "estimate": "semreg:estimatetransform", "assess": "semreg:assessaccuracy",
              "all": "semreg:register", "apply": "semreg:applytransform",
              "corridor": "semreg:registercorridor"}
# files a stage reads from the folder (keys of FILES): written by an earlier stage
NEEDS = {"segment": ["intensity"], "match": ["intensity", "ortho_semantic",
                                             "intensity_semantic"],
         "filter": ["matches"], "estimate": ["kept"], "assess": ["transform"],
         "apply": ["transform"]}
# files a stage writes: all present means the stage has run on this folder
WRITES = {"rasterize": ["intensity"],
          "segment": ["ortho_semantic", "ortho_markings", "intensity_semantic",
                      "intensity_markings"],
          "match": ["matches"], "filter": ["kept", "rejected"],
          "estimate": ["transform", "residuals"], "assess": ["report"]}
# FILES key → (layer name, kind, style, visible after its own stage); the class rasters start
# hidden, as the marking polygons show the same
LAYERS = {"intensity": (tr("Intensity (point cloud)"), "raster", style_intensity, True),
          "ortho_semantic": (tr("Ortho markings raster"), "raster", style_semantic, False),
          "intensity_semantic": (tr("Intensity markings raster"), "raster", style_semantic,
                                 False),
          "ortho_markings": (tr("Ortho markings"), "vector", style_markings, True),
          "intensity_markings": (tr("Intensity markings"), "vector", style_markings, True),
          "matches": (tr("All matches"), "vector", style_candidates, True),
          "kept": (tr("Kept matches"), "vector", style_matches, True),
          "rejected": (tr("Rejected matches"), "vector", style_matches, True),
          "residuals": (tr("Match residuals (×100)"), "vector", style_residuals, True),
          "assess_residuals": (tr("Control-point residuals (×100)"), "vector", style_residuals,
                               True)}
REGISTER_LAYERS = ["intensity", "ortho_semantic", "intensity_semantic", "ortho_markings",
                   "intensity_markings", "matches", "kept", "rejected", "residuals",
                   "assess_residuals"]
# the first view after a full run: the kept matches over the markings on the ortho; the rest
# is in the group, switched off (the opaque intensity and 100× arrows would hide the ortho)
REGISTER_VISIBLE = {"ortho_markings", "intensity_markings", "kept"}


def files(folder):
    """{FILES key: path} inside the run folder."""
    return {k: os.path.join(folder, v) for k, v in FILES.items()}


def corridor_files(folder):
    """{key: path} of a corridor run's products inside the run folder."""
    return {k: os.path.join(folder, v) for k, v in CORRIDOR_FILES.items()}


def unavailable_reason(key):
    """Why the algorithm behind a stage (or 'all', 'apply') cannot run; '' when it can."""
    alg = QgsApplication.processingRegistry().algorithmById(ALGORITHMS[key])
    if alg is None:
        return tr("{alg} is not available in this installation").format(alg=ALGORITHMS[key])
    return alg.reason if isinstance(alg, MissingPackageAlgorithm) else ""


def available(key):
    return not unavailable_reason(key)


def done(key, folder):
    """Whether stage `key` has written all its files in `folder`."""
    f = files(folder)
    return all(os.path.exists(f[k]) for k in WRITES[key])


def _mtimes(folder, keys):
    f = files(folder)
    return [os.path.getmtime(f[k]) for k in keys if os.path.exists(f[k])]


def outdated(key, folder):
    """Whether stage `key`'s files are older than those of a stage before it (that stage ran
    again since) or come from an outdated stage: its figures no longer hold."""
    if not done(key, folder) or key not in NEEDS:
        return False
    oldest = min(_mtimes(folder, WRITES[key]))
    if any(t > oldest for t in _mtimes(folder, NEEDS[key])):
        return True
    earlier = {s for s, keys in WRITES.items() if set(keys) & set(NEEDS[key])}
    return any(outdated(s, folder) for s in earlier)


def current(key, folder):
    """Done and not outdated: what the ✓ on a stage button says."""
    return done(key, folder) and not outdated(key, folder)


def stale_files(folder):
    """FILES keys written by outdated stages (the summary leaves their figures out)."""
    out = set()
    for key in STAGES:
        if outdated(key, folder):
            out |= set(WRITES[key])
    if "report" in out:
        out |= {"report_json", "report_csv", "assess_residuals"}
    if "transform" in out:
        out |= {"points"}
    return out


def stage_at_work(folder, since):
    """The first stage (a key of STAGES) whose files a full run started at `since` (a time)
    has not written yet; None when all are written."""
    f = files(folder)
    for key in STAGES:
        if not all(os.path.exists(f[k]) and os.path.getmtime(f[k]) >= since
                   for k in WRITES[key]):
            return key
    return None


def not_las(path):
    """Why `path` is no LAS/LAZ file ('' when its signature is LASF, as every LAS/LAZ's)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4)
    except OSError as exc:
        return tr("{path} cannot be read: {err}").format(path=path, err=exc.strerror or exc)
    if head == b"LASF":
        return ""
    return tr("{path} is not a LAS/LAZ point cloud (a LAS or LAZ file begins with the "
              "signature LASF); choose .las or .laz files").format(path=path)


def enum_options(key, name):
    """[(option key, label)] of enum parameter `name` of the stage's algorithm ([] when the
    algorithm is not there)."""
    alg = QgsApplication.processingRegistry().algorithmById(ALGORITHMS[key])
    param = alg.parameterDefinition(name) if alg is not None else None
    return [(option_key(name, o), o) for o in param.options()] if param is not None else []


def missing_inputs(key, params):
    """Messages for what keeps stage `key` from running with `params` (empty when ready)."""
    out = []
    if not params["output_folder"]:
        out.append(tr("choose an output folder"))
    reads_clouds = key in ("rasterize", "all", "apply", "corridor")
    if reads_clouds and not params["pointclouds"]:
        out.append(tr("choose the point cloud (LAS/LAZ files or a point-cloud layer)"))
    if reads_clouds:
        out += [m for m in map(not_las, params["pointclouds"]) if m]
    if key in ("rasterize", "segment", "match", "filter", "all", "corridor") \
            and not params["ortho"]:
        out.append(tr("choose the orthophoto"))
    if key == "assess" and not params["control_points"]:
        out.append(tr("choose a control-point layer to assess on"))
    if params["output_folder"]:
        f = files(params["output_folder"])
        for need in NEEDS.get(key, []):
            if not os.path.exists(f[need]):
                out.append(tr("{file} is missing in the output folder; run the stage that "
                              "writes it first").format(file=FILES[need]))
    return out


def enum_index(alg_id, name, value):
    """Index of option `value` of an enum parameter (Processing takes enums by index)."""
    alg = QgsApplication.processingRegistry().algorithmById(alg_id)
    options = [option_key(name, o) for o in alg.parameterDefinition(name).options()] \
        if alg else []
    if value not in options:
        raise ValueError(f"{alg_id} has no {name} option {option_label(name, value)!r} "
                         f"(options: {options})")
    return options.index(value)


def cell_size(params):
    """The run's cell size: the one chosen, else the ortho's pixel size."""
    return params["cell_size"] or raster_grid(params["ortho"]).dx


def method(params):
    return PRESETS[params["preset"]][1]


def layer_specs(folder, keys, visible=None):
    """LayerSpecs of FILES keys; `visible` (a set of keys) overrides which start switched on."""
    f = files(folder)
    specs = [LayerSpec(f[k], *LAYERS[k]) for k in keys]
    if visible is not None:
        specs = [LayerSpec(s.path, s.name, s.kind, s.style, k in visible)
                 for k, s in zip(keys, specs)]
    return specs


def stage_steps(key, params):
    """The Steps of one stage (or of 'all' or 'apply')."""
    return _BUILDERS[key](params, files(params["output_folder"]))


def _rasterize(p, f):
    params = {"POINTCLOUDS": p["pointclouds"], "REFERENCE": p["ortho"], "OUTPUT": f["intensity"],
              "GROUND": enum_index(ALGORITHMS["rasterize"], "GROUND", p["ground"])}
    if p["cell_size"]:
        params["CELL_SIZE"] = p["cell_size"]
    return [Step(ALGORITHMS["rasterize"], params, tr("Rasterize point cloud"),
                 layer_specs(p["output_folder"], ["intensity"]))]


def _segment(p, f):
    alg = ALGORITHMS["segment"]
    steps = []
    for sensor, source in (("ortho", p["ortho"]), ("intensity", f["intensity"])):
        steps.append(Step(alg, {"INPUT": source, "SENSOR": enum_index(alg, "SENSOR", sensor),
                                "METHOD": enum_index(alg, "METHOD", p["segmentation"]),
                                "OUTPUT": f[f"{sensor}_semantic"],
                                "POLYGONS": f[f"{sensor}_markings"]},
                          tr("Segment markings ({sensor})").format(sensor=sensor),
                          layer_specs(p["output_folder"],
                                      [f"{sensor}_semantic", f"{sensor}_markings"])))
    return steps


def _match(p, f):
    alg = ALGORITHMS["match"]
    params = {"REFERENCE": p["ortho"], "TARGET": f["intensity"],
              "REFERENCE_SEMANTIC": f["ortho_semantic"],
              "TARGET_SEMANTIC": f["intensity_semantic"],
              "METHOD": enum_index(alg, "METHOD", method(p)), "CELL_SIZE": cell_size(p),
              "MAX_OFFSET": p["max_offset"], "MAX_ROTATION": p["max_rotation"],
              "OUTPUT": f["matches"]}
    return [Step(alg, params, tr("Match features"), layer_specs(p["output_folder"], ["matches"]))]


def _filter(p, f):
    alg = ALGORITHMS["filter"]
    params = {"INPUT": f["matches"], "DROP_POOR": p["drop_poor"], "MAX_OFFSET": p["max_offset"],
              "MAX_ROTATION": p["max_rotation"],
              "THRESHOLD": 5 * cell_size(p), "MODEL": enum_index(alg, "MODEL", p["model"]),
              "KEPT": f["kept"], "REJECTED": f["rejected"]}
    return [Step(alg, params, tr("Filter matches"),
                 layer_specs(p["output_folder"], ["kept", "rejected"]))]


def _estimate(p, f):
    alg = ALGORITHMS["estimate"]
    params = {"INPUT": f["kept"], "MODEL": enum_index(alg, "MODEL", p["model"]),
              "REFERENCE_SEMANTIC": f["ortho_semantic"],
              "TARGET_SEMANTIC": f["intensity_semantic"], "TARGET": f["intensity"],
              "MAX_OFFSET": p["max_offset"], "MAX_ROTATION": p["max_rotation"],
              "ACCEPT_DOUBTFUL": p["accept_doubtful"],
              "TRANSFORM": f["transform"], "RESIDUALS": f["residuals"], "POINTS": f["points"]}
    return [Step(alg, params, tr("Estimate transform"),
                 layer_specs(p["output_folder"], ["residuals"]))]


def _assess(p, f):
    params = {"CONTROL_POINTS": p["control_points"], "TRANSFORM": f["transform"],
              "RESIDUALS": f["assess_residuals"], "REPORT": f["report"],
              "REPORT_JSON": f["report_json"], "REPORT_CSV": f["report_csv"]}
    return [Step(ALGORITHMS["assess"], params, tr("Assess accuracy"),
                 layer_specs(p["output_folder"], ["assess_residuals"]))]


def _register(p, f):
    alg = ALGORITHMS["all"]
    params = {"ORTHO": p["ortho"], "POINTCLOUDS": p["pointclouds"],
              "OUTPUT_FOLDER": p["output_folder"],
              "GROUND": enum_index(alg, "GROUND", p["ground"]),
              "SEGMENTATION": enum_index(alg, "SEGMENTATION", p["segmentation"]),
              "METHOD": enum_index(alg, "METHOD", method(p)), "MAX_OFFSET": p["max_offset"],
              "MAX_ROTATION": p["max_rotation"], "DROP_POOR": p["drop_poor"],
              "MODEL": enum_index(alg, "MODEL", p["model"]),
              "ACCEPT_DOUBTFUL": p["accept_doubtful"], "WRITE_REGISTERED": p["write_registered"]}
    if p["cell_size"]:
        params["CELL_SIZE"] = p["cell_size"]
    if p["control_points"]:
        params["CONTROL_POINTS"] = p["control_points"]
    return [Step(alg, params, tr("Register (all stages)"),
                 layer_specs(p["output_folder"], REGISTER_LAYERS, REGISTER_VISIBLE))]


def _corridor(p, f):
    """The whole drive, segment by segment, in this QGIS process: a local Dask cluster would
    start its workers from QGIS's own executable (batch runs on Dask go through qgis_process
    or the Processing dialog's ENGINE and SCHEDULER)."""
    alg = ALGORITHMS["corridor"]
    params = {"ORTHO": p["ortho"], "POINTCLOUDS": p["pointclouds"],
              "OUTPUT_FOLDER": p["output_folder"], "MAX_OFFSET": p["max_offset"],
              "MAX_ROTATION": p["max_rotation"], "ACCEPT_DOUBTFUL": p["accept_doubtful"],
              "ENGINE": enum_index(alg, "ENGINE", "sequential"),
              "WRITE_REGISTERED": p["write_registered"]}
    if p["cell_size"]:
        params["CELL_SIZE"] = p["cell_size"]
    shift = LayerSpec(corridor_files(p["output_folder"])["shift_field"],
                      tr("Corridor shift field (band 1 dx, band 2 dy, m)"), "raster",
                      style_shift)
    return [Step(alg, params, tr("Register the whole drive (corridor)"), [shift])]


def _apply(p, f):
    params = {"INPUTS": p["pointclouds"], "TRANSFORM": f["transform"], "SUFFIX": "_registered",
              "OUTPUT_FOLDER": os.path.join(p["output_folder"], "registered")}
    return [Step(ALGORITHMS["apply"], params, tr("Apply transform to the point cloud"))]


_BUILDERS = {"rasterize": _rasterize, "segment": _segment, "match": _match, "filter": _filter,
             "estimate": _estimate, "assess": _assess, "all": _register, "apply": _apply,
             "corridor": _corridor}


def written_files(steps):
    """Paths the steps will (re)write, whose layers must be closed before they run."""
    return [spec.path for step in steps for spec in step.layers]
