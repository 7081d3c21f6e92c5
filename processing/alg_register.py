"""semreg:register — the whole registration in one run, every product in one folder."""
from qgis.core import (QgsProcessing, QgsProcessingOutputFile, QgsProcessingOutputNumber,
                       QgsProcessingOutputRasterLayer, QgsProcessingOutputString,
                       QgsProcessingOutputVectorLayer, QgsProcessingParameterBoolean,
                       QgsProcessingParameterCrs, QgsProcessingParameterEnum,
                       QgsProcessingParameterFeatureSource, QgsProcessingParameterFile,
                       QgsProcessingParameterFolderDestination,
                       QgsProcessingParameterMultipleLayers, QgsProcessingParameterNumber,
                       QgsProcessingParameterRasterLayer)

from ..core.estimate import CHOICES
from ..core.match.methods import METHODS
from ..core.pipeline import RegisterParams, register
from .alg_rasterize import GROUND
from .base import SemregAlgorithm, progress_for
from .qgis_io import control_points_from_source, raster_file
from .styles import load_styled, style_markings, style_matches, style_residuals

Number = QgsProcessingParameterNumber.Type
SEGMENTATION = ["classical", "onnx", "learned"]
MATCH_ON = ["semantic", "original"]
# output name → (key in core.pipeline.FILES, output class, label, style when loaded)
PRODUCTS = {
    "TRANSFORM": ("transform", QgsProcessingOutputFile, "Transform JSON", None),
    "REPORT": ("report", QgsProcessingOutputFile, "Accuracy report (HTML)", None),
    "MANIFEST": ("manifest", QgsProcessingOutputFile, "Run manifest", None),
    "VERIFICATION": ("verification", QgsProcessingOutputFile, "Verification (JSON)", None),
    "INTENSITY": ("intensity", QgsProcessingOutputRasterLayer, "Intensity raster", None),
    "ORTHO_SEMANTIC": ("ortho_semantic", QgsProcessingOutputRasterLayer, "Ortho markings raster",
                       None),
    "INTENSITY_SEMANTIC": ("intensity_semantic", QgsProcessingOutputRasterLayer,
                           "Intensity markings raster", None),
    "ORTHO_MARKINGS": ("ortho_markings", QgsProcessingOutputVectorLayer, "Ortho markings",
                       style_markings),
    "INTENSITY_MARKINGS": ("intensity_markings", QgsProcessingOutputVectorLayer,
                           "Intensity markings", style_markings),
    "KEPT_MATCHES": ("kept", QgsProcessingOutputVectorLayer, "Kept matches", style_matches),
    "REJECTED_MATCHES": ("rejected", QgsProcessingOutputVectorLayer, "Rejected matches",
                         style_matches),
    "RESIDUALS": ("residuals", QgsProcessingOutputVectorLayer, "Match residuals",
                  style_residuals),
}


class RegisterAlgorithm(SemregAlgorithm):
    NAME = "register"
    DISPLAY = "Register point cloud to ortho (full run)"
    HELP = ("Runs the whole chain: rasterize the point clouds' ground intensity on the ortho "
            "grid, segment road markings in both rasters, match keypoints on the semantic "
            "images, drop matches whose classes differ, RANSAC, fit the transform, verify it "
            "against all the markings of the overlap and assess it. A transform the "
            "verification fails (or doubts, unless accepted) ends the run with the reasons "
            "and no transform.json. Every product goes into the output folder (intensity "
            "raster, semantic rasters, marking polygons, kept and rejected matches, "
            "transform JSON, verification, .points, report, and the registered LAZ when "
            "asked), with a run manifest of inputs, parameters, versions, model hashes and "
            "timings per stage.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        d = RegisterParams()
        p = self.addHelpedParameter
        p(QgsProcessingParameterRasterLayer("ORTHO", self.tr("Orthophoto (reference)")),
          "The UAV orthophoto the point cloud is registered to (a GeoTIFF or a VRT of a "
          "mosaic): only the window the point cloud can lie on under the offset and rotation "
          "limits is read.")
        p(QgsProcessingParameterMultipleLayers("POINTCLOUDS", self.tr("Point clouds (LAS/LAZ)"),
                                               QgsProcessing.SourceType.TypeFile),
          "One or more LAS/LAZ files of the drive, all in one CRS: the ortho's, or another "
          "one whose points are moved into the ortho's CRS with PROJ as they are read (the "
          "transform and the registered copies are then in the ortho's CRS).")
        p(QgsProcessingParameterCrs("CRS", self.tr("Point-cloud CRS (override)"), optional=True),
          "The point clouds' CRS, for files that do not carry one (or carry a wrong one).",
          advanced=True)
        p(QgsProcessingParameterNumber("CELL_SIZE", self.tr("Cell size (m)"), Number.Double,
                                       optional=True, minValue=0.001),
          "Cell size of the intensity raster and of matching. Default: the ortho's pixel size.")
        p(QgsProcessingParameterFolderDestination("OUTPUT_FOLDER", self.tr("Output folder")),
          "Folder for every product of the run (created if missing).")
        p(QgsProcessingParameterEnum("GROUND", self.tr("Ground selection"), GROUND,
                                     defaultValue=0),
          "csf: cloth simulation filter; classification: class 2 of the files; none.")
        p(QgsProcessingParameterEnum("SEGMENTATION", self.tr("Segmentation"), SEGMENTATION,
                                     defaultValue=0),
          "classical: training-free marking extraction; onnx: your YOLO-seg models below; "
          "learned: the plugin's shipped markings network (models/markings_unet.onnx), or "
          "networks of its kind given below.")
        for name, label in (("ORTHO_MODEL", "Ortho segmentation model (ONNX)"),
                            ("INTENSITY_MODEL", "Intensity segmentation model (ONNX)")):
            p(QgsProcessingParameterFile(name, self.tr(label), extension="onnx", optional=True),
              "Ultralytics YOLOv8/YOLO11-seg ONNX export, used when segmentation is 'onnx' "
              "(with 'learned': another markings network in place of the shipped one).",
              advanced=True)
        p(QgsProcessingParameterFile("CLASS_MAP", self.tr("Class map (JSON)"), extension="json",
                                     optional=True),
          "Maps the models' labels onto the plugin's classes.", advanced=True)
        p(QgsProcessingParameterEnum("METHOD", self.tr("Matching method"), list(METHODS),
                                     defaultValue=METHODS.index(d.method)),
          "Keypoint detector and matcher: XFeat + LighterGlue (fast default), ALIKED + "
          "LightGlue (accurate), SIFT/RootSIFT + FLANN (classical baselines).")
        p(QgsProcessingParameterEnum("MATCH_ON", self.tr("Match on"), MATCH_ON, defaultValue=0),
          "semantic: the marking rasters (the paper's way); original: the rasters themselves.")
        p(QgsProcessingParameterNumber("MAX_OFFSET", self.tr("Largest expected offset (m)"),
                                       Number.Double, d.max_offset, minValue=0.1),
          "Upper bound of the point cloud's shift at the centre of its data. A rotation "
          "about that centre (below) moves far points farther: the two are combined over "
          "the area, so give each as you know it.")
        p(QgsProcessingParameterNumber("MAX_ROTATION", self.tr("Largest rotation (°)"),
                                       Number.Double, d.max_rotation, minValue=0.0,
                                       maxValue=90.0),
          "Rotations up to this (about the centre of the point cloud's data) are searched "
          "over the whole overlap before matching.")
        p(QgsProcessingParameterBoolean("DROP_POOR", self.tr("Drop poor-anchor classes"),
                                        d.drop_poor),
          "Drop matches on long lines (edge, restriction, no-parking lines).")
        p(QgsProcessingParameterEnum("MODEL", self.tr("Transform model"), CHOICES,
                                     defaultValue=0),
          "auto (default; see semreg:estimatetransform): the affine when the matches "
          "determine its shear and second scale, else the similarity. Or affine (6 "
          "parameters), similarity (4) or translation (2).")
        p(QgsProcessingParameterNumber("RANSAC_THRESHOLD", self.tr("RANSAC threshold (m)"),
                                       Number.Double, optional=True, minValue=0.0001),
          "Largest residual of a kept match. Default: five cells.", advanced=True)
        p(QgsProcessingParameterBoolean("ACCEPT_DOUBTFUL", self.tr("Accept a doubtful "
                                                                   "transform"), False),
          "Keep a transform the verification doubts (e.g. markings that repeat, or matches "
          "on a single marking), after checking it yourself. A failed one is never kept.")
        p(QgsProcessingParameterFeatureSource("CONTROL_POINTS", self.tr("Control points"),
                                              [QgsProcessing.SourceType.TypeVectorPoint],
                                              optional=True),
          "Control/check points to assess the result on (else the kept matches are used).")
        p(QgsProcessingParameterBoolean("WRITE_REGISTERED", self.tr("Write registered LAZ"),
                                        False),
          "Also write registered copies of the point clouds into <folder>/registered.")
        for name, (_, cls, label, _) in PRODUCTS.items():
            self.addOutput(cls(name, self.tr(label)))
        for name, label in (("N_KEPT", "Kept matches"), ("RMSE_2D", "Match RMSE 2D (m)"),
                            ("CHECK_RMSE_2D", "Check-point RMSE 2D (m)")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputString("VERDICT", self.tr("Verification verdict")))

    def run_stage(self, parameters, context, feedback):
        enum = lambda name, values: values[self.parameterAsEnum(parameters, name, context)]  # noqa
        cps = self.parameterAsSource(parameters, "CONTROL_POINTS", context)
        params = RegisterParams(
            cell_size=(self.parameterAsDouble(parameters, "CELL_SIZE", context)
                       if parameters.get("CELL_SIZE") not in (None, "") else None),
            crs=self.override_crs(parameters, context),
            ground=enum("GROUND", GROUND), segmentation=enum("SEGMENTATION", SEGMENTATION),
            ortho_model=self.parameterAsFile(parameters, "ORTHO_MODEL", context) or None,
            intensity_model=self.parameterAsFile(parameters, "INTENSITY_MODEL", context) or None,
            class_map=self.parameterAsFile(parameters, "CLASS_MAP", context) or None,
            method=enum("METHOD", METHODS), match_on=enum("MATCH_ON", MATCH_ON),
            max_offset=self.parameterAsDouble(parameters, "MAX_OFFSET", context),
            max_rotation=self.parameterAsDouble(parameters, "MAX_ROTATION", context),
            drop_poor=self.parameterAsBool(parameters, "DROP_POOR", context),
            ransac_threshold=(self.parameterAsDouble(parameters, "RANSAC_THRESHOLD", context)
                              if parameters.get("RANSAC_THRESHOLD") not in (None, "") else None),
            model=enum("MODEL", CHOICES),
            accept_doubtful=self.parameterAsBool(parameters, "ACCEPT_DOUBTFUL", context),
            control_points=control_points_from_source(cps) if cps is not None else None,
            write_registered=self.parameterAsBool(parameters, "WRITE_REGISTERED", context))
        folder = self.parameterAsString(parameters, "OUTPUT_FOLDER", context)
        paths, manifest = register(raster_file(self, parameters, "ORTHO", context),
                                   self.parameterAsFileList(parameters, "POINTCLOUDS", context),
                                   folder, params, progress_for(feedback))
        out = {"OUTPUT_FOLDER": folder}
        for name, (key, cls, label, style) in PRODUCTS.items():
            out[name] = paths[key]
            if cls is not QgsProcessingOutputFile:
                load_styled(context, paths[key], label, style)
        stages = manifest["stages"]
        out["N_KEPT"] = stages["filter"]["kept"]
        out["RMSE_2D"] = manifest["residuals"]["rmse_2d"]
        check = stages["assess"]["check"].get("rmse_2d")
        out["CHECK_RMSE_2D"] = check if check is not None else float("nan")
        verification = manifest["verification"]
        out["VERDICT"] = verification["verdict"]
        for w in manifest["warnings"] + verification["reasons"]:
            feedback.reportError(w, fatalError=False)
        feedback.pushInfo(f"registered with {out['N_KEPT']} matches, verification "
                          f"{out['VERDICT']}; timings (s): {manifest['timings_s']}")
        return out

