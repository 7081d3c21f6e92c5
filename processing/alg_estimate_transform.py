"""semreg:estimatetransform — least-squares transform from the kept matches."""
from qgis.core import (QgsProcessing, QgsProcessingOutputNumber, QgsProcessingOutputString,
                       QgsProcessingParameterBoolean, QgsProcessingParameterEnum,
                       QgsProcessingParameterFeatureSource, QgsProcessingParameterFileDestination,
                       QgsProcessingParameterVectorDestination)

from ..core.estimate import MODELS, estimate_outputs, fit_transform
from .base import SemregAlgorithm
from .qgis_io import crs_strings, matches_from_source
from .styles import load_styled, style_residuals

MODEL_NAMES = list(MODELS)


class EstimateTransformAlgorithm(SemregAlgorithm):
    NAME = "estimatetransform"
    DISPLAY = "Estimate transform"
    HELP = ("Stage 5. Fits the transform that maps point-cloud coordinates onto the ortho "
            "(X = a·x + b·y + e, Y = c·x + d·y + f) by least squares on the matches, around a "
            "local origin so large map coordinates lose no precision. Writes the transform "
            "JSON (with residual statistics, standard errors, the decomposition into scales, "
            "rotation and shear, and warnings), the residual vectors and a QGIS Georeferencer "
            ".points file of the matches used.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterFeatureSource("INPUT", self.tr("Matches"),
                                              [QgsProcessing.SourceType.TypeVectorLine]),
          "Matches, normally the kept ones from semreg:filtermatches.")
        p(QgsProcessingParameterBoolean("ONLY_KEPT", self.tr("Use only kept matches"), True),
          "Skip features whose status is 'rejected' (for a layer that holds both).")
        p(QgsProcessingParameterEnum("MODEL", self.tr("Transform model"), MODEL_NAMES,
                                     defaultValue=0),
          "affine (6 parameters, the paper's), similarity (4: shift, rotation, one scale) or "
          "translation (2).")
        p(QgsProcessingParameterFileDestination("TRANSFORM", self.tr("Transform JSON"),
                                                "JSON files (*.json)"),
          "The transform file read by semreg:assessaccuracy and semreg:applytransform.")
        res = QgsProcessingParameterVectorDestination("RESIDUALS", self.tr("Residual vectors"),
                                                      QgsProcessing.SourceType.TypeVectorLine,
                                                      optional=True)
        res.setSupportsNonFileBasedOutput(False)
        p(res, "Lines from each match's reference point to where the transform puts its "
               "point-cloud point (fields dx, dy, residual).")
        p(QgsProcessingParameterFileDestination("POINTS", self.tr("Georeferencer .points file"),
                                                "QGIS GCP files (*.points)", optional=True),
          "The matches used, as a QGIS Georeferencer .points file.")
        for name, label in (("RMSE_2D", "RMSE 2D (m)"), ("N_MATCHES", "Matches used")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputString("WARNINGS", self.tr("Warnings")))

    def run_stage(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, "INPUT", context)
        matches = matches_from_source(
            source, only_kept=self.parameterAsBool(parameters, "ONLY_KEPT", context))
        model = MODEL_NAMES[self.parameterAsEnum(parameters, "MODEL", context)]
        fit = fit_transform(matches.src, matches.dst, model)
        crs, wkt = crs_strings(source.sourceCrs())
        out = {"TRANSFORM": self.parameterAsFileOutput(parameters, "TRANSFORM", context),
               "RESIDUALS": self.parameterAsOutputLayer(parameters, "RESIDUALS", context) or None,
               "POINTS": self.parameterAsFileOutput(parameters, "POINTS", context) or None}
        doc = estimate_outputs(fit, matches, crs, wkt, out["TRANSFORM"], out["RESIDUALS"],
                               out["POINTS"], {"matches_layer": source.sourceName()})
        for w in fit.warnings:
            feedback.reportError(w, fatalError=False)
        if out["RESIDUALS"]:
            load_styled(context, out["RESIDUALS"], "residuals", style_residuals)
        feedback.pushInfo(f"{model} from {len(matches)} matches: RMSE "
                          f"{doc['residuals']['rmse_2d']:.4f} m")
        out.update({"RMSE_2D": doc["residuals"]["rmse_2d"], "N_MATCHES": len(matches),
                    "WARNINGS": "; ".join(fit.warnings)})
        return out
