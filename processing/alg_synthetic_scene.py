"""semreg:syntheticscene — a road scene with known truth, to try the plugin without data."""
from qgis.core import (QgsProcessingOutputFile, QgsProcessingOutputRasterLayer,
                       QgsProcessingOutputVectorLayer, QgsProcessingParameterBoolean,
                       QgsProcessingParameterCrs, QgsProcessingParameterEnum,
                       QgsProcessingParameterFolderDestination, QgsProcessingParameterNumber)

from ..core.synthetic.scene import SceneParams, generate_scene
from ..core.synthetic.style import LAYOUTS
from .base import SemregAlgorithm, progress_for

Number = QgsProcessingParameterNumber.Type


class SyntheticSceneAlgorithm(SemregAlgorithm):
    NAME = "syntheticscene"
    DISPLAY = "Synthetic road scene (demo data)"
    GROUP = "Data"
    HELP = ("Writes a synthetic street scene with known truth into a folder: a UAV RGB "
            "orthophoto (GeoTIFF), an MLS point cloud (LAZ 1.4) misaligned by a known affine, "
            "the marking polygons with their class, the truth transform JSON, and control "
            "points (GeoPackage and QGIS Georeferencer .points). The same seed gives the same "
            "scene. Use it to try the pipeline, or to measure it against the truth. With "
            "'Randomize' the seed also draws the layout, the marking standard, the surface, "
            "the occluders, both sensors' character and an affine misalignment from the "
            "ranges real roads span (README, Synthetic scenes).")
    LAYOUT_OPTIONS = ("random",) + LAYOUTS

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        d = SceneParams()
        p = self.addHelpedParameter
        p(QgsProcessingParameterNumber("SEED", self.tr("Seed"), Number.Integer, d.seed, minValue=0),
          "Random seed: the same seed gives the same scene and the same misalignment.")
        p(QgsProcessingParameterBoolean("RANDOMIZE", self.tr("Randomize the world"), False),
          "Off: the demo's one style (Taiwanese markings, a four-way junction). On: the seed "
          "draws the layout (unless one is chosen), the marking standard, worn paint, surface, "
          "occluders, sensor character and x/y scales and shear of the misalignment.")
        p(QgsProcessingParameterEnum("LAYOUT", self.tr("Layout"), self.LAYOUT_OPTIONS,
                                     defaultValue=0, optional=True),
          "Kind of road: 'random' lets the seed choose (with Randomize off, 'random' keeps "
          "the demo's four-way junction unless another layout is chosen).")
        p(QgsProcessingParameterNumber("WIDTH", self.tr("Scene width across the road (m)"),
                                       Number.Double, 64.0, minValue=20.0, maxValue=500.0),
          "Metres across the main road (the scene is LENGTH × WIDTH); 40 with LENGTH 40 makes "
          "a 40 × 40 m junction.", advanced=True)
        p(QgsProcessingParameterNumber("LENGTH", self.tr("Road length (m)"), Number.Double,
                                       d.length, minValue=20.0, maxValue=5000.0),
          "Length of the main road. An intersection comes every 150 m (at least one). "
          "80 m makes a demo scene; several hundred metres a benchmark corridor.")
        p(QgsProcessingParameterNumber("CELL_SIZE", self.tr("Ortho cell size (m)"), Number.Double,
                                       d.cell, minValue=0.005, maxValue=1.0),
          "Ground sampling distance of the orthophoto, in metres.")
        # optional: QGIS 3.22 rejects a missing CRS value even when the parameter has a default
        p(QgsProcessingParameterCrs("CRS", self.tr("CRS"), d.crs, optional=True),
          "Projected CRS of all outputs (metres). Default TWD97 / TM2 (EPSG:3826).")
        p(QgsProcessingParameterNumber("DENSITY", self.tr("Point density beside the vehicle "
                                                          "(pts/m²)"), Number.Double, d.density,
                                       minValue=10.0, maxValue=20000.0),
          "Ground point density 1–3 m beside the survey vehicle; it falls with range.")
        p(QgsProcessingParameterNumber("SHIFT_MAX", self.tr("Maximum shift (m)"), Number.Double,
                                       d.shift_max, minValue=0.0, maxValue=10.0),
          "Largest horizontal shift of the point cloud (the POS error). The drawn shift lies "
          "between half of it and all of it.")
        p(QgsProcessingParameterNumber("ROTATION_MAX", self.tr("Maximum rotation (°)"),
                                       Number.Double, d.rotation_max, minValue=0.0,
                                       maxValue=45.0),
          "Largest rotation of the point cloud about the scene centre, in degrees.")
        p(QgsProcessingParameterNumber("SCALE_MAX_PPM", self.tr("Maximum scale error (ppm)"),
                                       Number.Double, d.scale_max_ppm, minValue=0.0,
                                       maxValue=100000.0),
          "Largest scale error, in parts per million (3000 = 3 per mille).", advanced=True)
        p(QgsProcessingParameterNumber("DRIFT_X", self.tr("Drift east per 100 m (m)"),
                                       Number.Double, 0.0, minValue=-5.0, maxValue=5.0),
          "Slow drift added along the trajectory (east component, metres per 100 m driven); "
          "the truth transform then holds only on average.", advanced=True)
        p(QgsProcessingParameterNumber("DRIFT_Y", self.tr("Drift north per 100 m (m)"),
                                       Number.Double, 0.0, minValue=-5.0, maxValue=5.0),
          "North component of the drift, metres per 100 m driven.", advanced=True)
        p(QgsProcessingParameterNumber("N_CONTROL", self.tr("Control points"), Number.Integer,
                                       d.n_control, minValue=3, maxValue=200),
          "Number of marking corners written as control points; every third is a check point.")
        p(QgsProcessingParameterNumber("PICKING_NOISE", self.tr("Picking noise (m)"),
                                       Number.Double, d.picking_noise, minValue=0.0,
                                       maxValue=0.5),
          "Standard deviation of the noise on each control point's two ends, per axis.",
          advanced=True)
        p(QgsProcessingParameterNumber("ORIGIN_X", self.tr("Scene origin X"), Number.Double,
                                       d.origin[0]),
          "Map X of the scene's lower-left corner, in the chosen CRS.", advanced=True)
        p(QgsProcessingParameterNumber("ORIGIN_Y", self.tr("Scene origin Y"), Number.Double,
                                       d.origin[1]),
          "Map Y of the scene's lower-left corner, in the chosen CRS.", advanced=True)
        p(QgsProcessingParameterFolderDestination("OUTPUT_FOLDER", self.tr("Output folder")),
          "Folder that receives the scene's files (created if missing).")
        for name, label, cls in (("ORTHO", "Orthophoto", QgsProcessingOutputRasterLayer),
                                 ("MARKINGS", "Marking truth", QgsProcessingOutputVectorLayer),
                                 ("CONTROL_POINTS", "Control points",
                                  QgsProcessingOutputVectorLayer),
                                 ("POINTCLOUD", "Point cloud (LAZ)", QgsProcessingOutputFile),
                                 ("TRUTH", "Truth transform (JSON)", QgsProcessingOutputFile),
                                 ("POINTS_FILE", "Control points (.points)",
                                  QgsProcessingOutputFile)):
            self.addOutput(cls(name, self.tr(label)))

    def run_stage(self, parameters, context, feedback):
        num = lambda name: self.parameterAsDouble(parameters, name, context)  # noqa: E731
        crs = self.parameterAsCrs(parameters, "CRS", context)
        params = SceneParams(
            seed=self.parameterAsInt(parameters, "SEED", context), length=num("LENGTH"),
            cell=num("CELL_SIZE"), crs=(crs.authid() or crs.toWkt()) if crs.isValid() else
            SceneParams.crs,
            origin=(num("ORIGIN_X"), num("ORIGIN_Y")), density=num("DENSITY"),
            shift_max=num("SHIFT_MAX"), rotation_max=num("ROTATION_MAX"),
            scale_max_ppm=num("SCALE_MAX_PPM"), drift_per_100m=(num("DRIFT_X"), num("DRIFT_Y")),
            n_control=self.parameterAsInt(parameters, "N_CONTROL", context),
            picking_noise=num("PICKING_NOISE"),
            randomize=self.parameterAsBool(parameters, "RANDOMIZE", context),
            layout=self._layout(parameters, context), width=num("WIDTH"))
        folder = self.parameterAsString(parameters, "OUTPUT_FOLDER", context)
        paths = generate_scene(folder, params, progress_for(feedback))
        for key in ("ortho", "markings", "control_points"):
            context.addLayerToLoadOnCompletion(
                paths[key], context.LayerDetails(key.replace("_", " "), context.project(), key))
        return {"ORTHO": paths["ortho"], "MARKINGS": paths["markings"],
                "CONTROL_POINTS": paths["control_points"], "POINTCLOUD": paths["pointcloud"],
                "TRUTH": paths["truth"], "POINTS_FILE": paths["points"], "OUTPUT_FOLDER": folder}

    def _layout(self, parameters, context):
        """The chosen layout's name; 'random' only matters with RANDOMIZE on."""
        choice = self.LAYOUT_OPTIONS[self.parameterAsEnum(parameters, "LAYOUT", context)]
        randomize = self.parameterAsBool(parameters, "RANDOMIZE", context)
        return choice if choice != "random" or randomize else None
