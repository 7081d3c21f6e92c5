"""The dock's plain parameters → the Processing calls of each stage, on the run folder's files.

Every stage reads and writes the fixed file names of core.pipeline.FILES inside the output
folder, so stages run one by one chain exactly like `semreg:register` does in one go, and a
stage can be redone after editing its inputs.
"""
import os

from qgis.core import QgsApplication

from ..core.pipeline import FILES
from ..core.raster_io import raster_grid
from ..processing.styles import style_markings, style_matches, style_residuals
from .layers import LayerSpec, style_candidates, style_intensity, style_semantic
from .runner import Step

# preset key → (label, matching method of semreg:matchfeatures / semreg:register)
PRESETS = {"fast": ("Fast (XFeat + LighterGlue)", "xfeat_lighterglue"),
           "accurate": ("Accurate (ALIKED + LightGlue)", "aliked_lightglue"),
           "classical": ("Classical (SIFT + FLANN)", "sift_flann")}
STAGES = {"rasterize": "Rasterize", "segment": "Segment", "match": "Match",
          "filter": "Filter", "estimate": "Estimate", "assess": "Assess"}
ALGORITHMS = {"rasterize": "semreg:rasterizepointcloud", "segment": "semreg:segmentmarkings",
              "match": "semreg:matchfeatures", "filter": "semreg:filtermatches",
              "estimate": "semreg:estimatetransform", "assess": "semreg:assessaccuracy",
              "all": "semreg:register", "apply": "semreg:applytransform"}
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
# FILES key → (layer name, kind, style, visible); the class rasters start hidden, as the
# marking polygons show the same
LAYERS = {"intensity": ("Intensity (point cloud)", "raster", style_intensity, True),
          "ortho_semantic": ("Ortho markings raster", "raster", style_semantic, False),
          "intensity_semantic": ("Intensity markings raster", "raster", style_semantic, False),
          "ortho_markings": ("Ortho markings", "vector", style_markings, True),
          "intensity_markings": ("Intensity markings", "vector", style_markings, True),
          "matches": ("All matches", "vector", style_candidates, True),
          "kept": ("Kept matches", "vector", style_matches, True),
          "rejected": ("Rejected matches", "vector", style_matches, True),
          "residuals": ("Match residuals (×100)", "vector", style_residuals, True),
          "assess_residuals": ("Control-point residuals (×100)", "vector", style_residuals,
                               True)}
REGISTER_LAYERS = ["intensity", "ortho_semantic", "intensity_semantic", "ortho_markings",
                   "intensity_markings", "matches", "kept", "rejected", "residuals",
                   "assess_residuals"]


def files(folder):
    """{FILES key: path} inside the run folder."""
    return {k: os.path.join(folder, v) for k, v in FILES.items()}


def available(key):
    """Whether the algorithm behind a stage (or 'all', 'apply') is registered."""
    return QgsApplication.processingRegistry().algorithmById(ALGORITHMS[key]) is not None


def done(key, folder):
    """Whether stage `key` has written all its files in `folder`."""
    f = files(folder)
    return all(os.path.exists(f[k]) for k in WRITES[key])


def missing_inputs(key, params):
    """Messages for what keeps stage `key` from running with `params` (empty when ready)."""
    out = []
    if not params["output_folder"]:
        out.append("choose an output folder")
    if key in ("rasterize", "all", "apply") and not params["pointclouds"]:
        out.append("choose the point cloud (LAS/LAZ files or a point-cloud layer)")
    if key in ("rasterize", "segment", "match", "filter", "all") and not params["ortho"]:
        out.append("choose the orthophoto")
    if key == "assess" and not params["control_points"]:
        out.append("choose a control-point layer to assess on")
    if params["output_folder"]:
        f = files(params["output_folder"])
        for need in NEEDS.get(key, []):
            if not os.path.exists(f[need]):
                out.append(f"{FILES[need]} is missing in the output folder; run the stage "
                           "that writes it first")
    return out


def enum_index(alg_id, name, value):
    """Index of option `value` of an enum parameter (Processing takes enums by index)."""
    alg = QgsApplication.processingRegistry().algorithmById(alg_id)
    options = list(alg.parameterDefinition(name).options()) if alg else []
    if value not in options:
        raise ValueError(f"{alg_id} has no {name} option {value!r} (options: {options})")
    return options.index(value)


def cell_size(params):
    """The run's cell size: the one chosen, else the ortho's pixel size."""
    return params["cell_size"] or raster_grid(params["ortho"]).dx


def method(params):
    return PRESETS[params["preset"]][1]


def layer_specs(folder, keys):
    f = files(folder)
    return [LayerSpec(f[k], *LAYERS[k]) for k in keys]


def stage_steps(key, params):
    """The Steps of one stage (or of 'all' or 'apply')."""
    return _BUILDERS[key](params, files(params["output_folder"]))


def _rasterize(p, f):
    params = {"POINTCLOUDS": p["pointclouds"], "REFERENCE": p["ortho"], "OUTPUT": f["intensity"],
              "GROUND": enum_index(ALGORITHMS["rasterize"], "GROUND", p["ground"])}
    if p["cell_size"]:
        params["CELL_SIZE"] = p["cell_size"]
    return [Step(ALGORITHMS["rasterize"], params, "Rasterize point cloud",
                 layer_specs(p["output_folder"], ["intensity"]))]


def _segment(p, f):
    alg = ALGORITHMS["segment"]
    steps = []
    for sensor, source in (("ortho", p["ortho"]), ("intensity", f["intensity"])):
        steps.append(Step(alg, {"INPUT": source, "SENSOR": enum_index(alg, "SENSOR", sensor),
                                "OUTPUT": f[f"{sensor}_semantic"],
                                "POLYGONS": f[f"{sensor}_markings"]},
                          f"Segment markings ({sensor})",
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
    return [Step(alg, params, "Match features", layer_specs(p["output_folder"], ["matches"]))]


def _filter(p, f):
    alg = ALGORITHMS["filter"]
    params = {"INPUT": f["matches"], "DROP_POOR": p["drop_poor"], "MAX_OFFSET": p["max_offset"],
              "THRESHOLD": 5 * cell_size(p), "MODEL": enum_index(alg, "MODEL", p["model"]),
              "KEPT": f["kept"], "REJECTED": f["rejected"]}
    return [Step(alg, params, "Filter matches",
                 layer_specs(p["output_folder"], ["kept", "rejected"]))]


def _estimate(p, f):
    alg = ALGORITHMS["estimate"]
    params = {"INPUT": f["kept"], "MODEL": enum_index(alg, "MODEL", p["model"]),
              "REFERENCE_SEMANTIC": f["ortho_semantic"],
              "TARGET_SEMANTIC": f["intensity_semantic"], "TARGET": f["intensity"],
              "TRANSFORM": f["transform"], "RESIDUALS": f["residuals"], "POINTS": f["points"]}
    return [Step(alg, params, "Estimate transform",
                 layer_specs(p["output_folder"], ["residuals"]))]


def _assess(p, f):
    params = {"CONTROL_POINTS": p["control_points"], "TRANSFORM": f["transform"],
              "RESIDUALS": f["assess_residuals"], "REPORT": f["report"],
              "REPORT_JSON": f["report_json"], "REPORT_CSV": f["report_csv"]}
    return [Step(ALGORITHMS["assess"], params, "Assess accuracy",
                 layer_specs(p["output_folder"], ["assess_residuals"]))]


def _register(p, f):
    alg = ALGORITHMS["all"]
    params = {"ORTHO": p["ortho"], "POINTCLOUDS": p["pointclouds"],
              "OUTPUT_FOLDER": p["output_folder"],
              "GROUND": enum_index(alg, "GROUND", p["ground"]),
              "METHOD": enum_index(alg, "METHOD", method(p)), "MAX_OFFSET": p["max_offset"],
              "MAX_ROTATION": p["max_rotation"], "DROP_POOR": p["drop_poor"],
              "MODEL": enum_index(alg, "MODEL", p["model"]),
              "WRITE_REGISTERED": p["write_registered"]}
    if p["cell_size"]:
        params["CELL_SIZE"] = p["cell_size"]
    if p["control_points"]:
        params["CONTROL_POINTS"] = p["control_points"]
    return [Step(alg, params, "Register (all stages)",
                 layer_specs(p["output_folder"], REGISTER_LAYERS))]


def _apply(p, f):
    params = {"INPUTS": p["pointclouds"], "TRANSFORM": f["transform"], "SUFFIX": "_registered",
              "OUTPUT_FOLDER": os.path.join(p["output_folder"], "registered")}
    return [Step(ALGORITHMS["apply"], params, "Apply transform to the point cloud")]


_BUILDERS = {"rasterize": _rasterize, "segment": _segment, "match": _match, "filter": _filter,
             "estimate": _estimate, "assess": _assess, "all": _register, "apply": _apply}


def written_files(steps):
    """Paths the steps will (re)write, whose layers must be closed before they run."""
    return [spec.path for step in steps for spec in step.layers]
