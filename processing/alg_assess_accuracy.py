"""semreg:assessaccuracy — residuals and RMSE of a transform on control/check points."""
from qgis.core import (QgsProcessing, QgsProcessingException, QgsProcessingOutputNumber,
                       QgsProcessingParameterEnum, QgsProcessingParameterFeatureSource,
                       QgsProcessingParameterFile, QgsProcessingParameterFileDestination,
                       QgsProcessingParameterNumber, QgsProcessingParameterVectorDestination)

from ..core.assess import gated_rmse, run_assessment
from ..core.estimate import CHOICES
from ..core.transform import read_transform_json
from .base import SemregAlgorithm
from .qgis_io import control_points_from_source, crs_strings
from .styles import load_styled, style_residuals

NUMBERS = [("CHECK_RMSE_X", "check", "rmse_x"), ("CHECK_RMSE_Y", "check", "rmse_y"),
           ("CHECK_RMSE_2D", "check", "rmse_2d"), ("CHECK_MEAN_2D", "check", "mean_2d"),
           ("CHECK_SHARE_5CM", "check", "share_under_5cm"),
           ("CHECK_SHARE_10CM", "check", "share_under_10cm"), ("N_CHECK", "check", "n"),
           ("CONTROL_RMSE_X", "control", "rmse_x"), ("CONTROL_RMSE_Y", "control", "rmse_y"),
           ("CONTROL_RMSE_2D", "control", "rmse_2d"), ("N_CONTROL", "control", "n")]


class AssessAccuracyAlgorithm(SemregAlgorithm):
    NAME = "assessaccuracy"
    DISPLAY = "Assess accuracy"
    HELP = ("Stage 6. Applies a transform to the point-cloud end of each enabled control point "
            "and compares it with the reference end: per-point residuals (dx, dy, 2D), RMSE in "
            "x, y and 2D, mean error and the share under 5 and 10 cm, for control and check "
            "points apart. Without a transform file the transform is fitted on the control "
            "points, and leave-one-out residuals are added. MAX_RMSE turns it into a quality "
            "gate: the algorithm fails (qgis_process exits non-zero) when the check-point RMSE "
            "(control, if there are no check points) exceeds it.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterFeatureSource("CONTROL_POINTS", self.tr("Control points"),
                                              [QgsProcessing.SourceType.TypeVectorPoint]),
          "Control-point layer (fields gcp_id, src_x, src_y, dst_x, dst_y, enabled, role, "
          "origin).")
        p(QgsProcessingParameterFile("TRANSFORM", self.tr("Transform JSON"), extension="json",
                                     optional=True),
          "Transform from semreg:estimatetransform. Leave empty to fit one on the control "
          "points (role 'control') and assess it on the check points.")
        p(QgsProcessingParameterEnum("MODEL", self.tr("Model when fitting"), CHOICES,
                                     defaultValue=0),
          "Model fitted on the control points when no transform file is given (auto: see "
          "semreg:estimatetransform; with few points it compares them by leave-one-out).")
        p(QgsProcessingParameterNumber("MAX_RMSE", self.tr("Fail above RMSE (m)"),
                                       QgsProcessingParameterNumber.Type.Double, optional=True,
                                       minValue=0.0),
          "Quality gate for batch runs: fail when the check-point 2D RMSE exceeds this.")
        res = QgsProcessingParameterVectorDestination("RESIDUALS", self.tr("Residual vectors"),
                                                      QgsProcessing.SourceType.TypeVectorLine,
                                                      optional=True)
        res.setSupportsNonFileBasedOutput(False)
        p(res, "Per-point residual vectors at the reference positions, with dx, dy, d2.")
        for name, label, filt in (("REPORT", "Report (HTML)", "HTML files (*.html)"),
                                  ("REPORT_JSON", "Report (JSON)", "JSON files (*.json)"),
                                  ("REPORT_CSV", "Residuals (CSV)", "CSV files (*.csv)")):
            p(QgsProcessingParameterFileDestination(name, self.tr(label), filt, optional=True),
              f"{label}: summary and per-point residuals.")
        for name, _, _ in NUMBERS:
            self.addOutput(QgsProcessingOutputNumber(name, name.replace("_", " ").lower()))

    def run_stage(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, "CONTROL_POINTS", context)
        points = control_points_from_source(source)
        path = self.parameterAsFile(parameters, "TRANSFORM", context)
        transform = read_transform_json(path)[0] if path else None
        _, wkt = crs_strings(source.sourceCrs())
        out = {k: (self.parameterAsOutputLayer(parameters, k, context) if k == "RESIDUALS"
                   else self.parameterAsFileOutput(parameters, k, context)) or None
               for k in ("RESIDUALS", "REPORT", "REPORT_JSON", "REPORT_CSV")}
        _, summary, _ = run_assessment(
            points, transform, CHOICES[self.parameterAsEnum(parameters, "MODEL", context)],
            wkt, out["RESIDUALS"], out["REPORT_JSON"], out["REPORT_CSV"], out["REPORT"],
            {"control_points": source.sourceName(), "transform_file": path or "(fitted)"})
        if out["RESIDUALS"]:
            load_styled(context, out["RESIDUALS"], "control-point residuals", style_residuals)
        for name, group, key in NUMBERS:
            value = summary[group].get(key)
            out[name] = value if value is not None else float("nan")
        group, rmse = gated_rmse(summary)
        feedback.pushInfo(f"{group} points: RMSE 2D {rmse if rmse is not None else 'n/a'} m")
        limit = parameters.get("MAX_RMSE")
        if limit not in (None, "") and rmse is not None:
            limit = self.parameterAsDouble(parameters, "MAX_RMSE", context)
            if rmse > limit:
                raise QgsProcessingException(
                    f"quality gate failed: {group}-point RMSE {rmse:.4f} m exceeds MAX_RMSE "
                    f"{limit:.4f} m (reports written: {out['REPORT'] or out['REPORT_JSON']})")
        return out
