"""semreg:estimatetransform — least-squares transform from the kept matches."""
from qgis.core import (QgsProcessing, QgsProcessingOutputNumber, QgsProcessingOutputString,
                       QgsProcessingParameterBoolean, QgsProcessingParameterEnum,
                       QgsProcessingParameterNumber,
                       QgsProcessingParameterFeatureSource, QgsProcessingParameterFileDestination,
                       QgsProcessingParameterRasterLayer, QgsProcessingParameterVectorDestination)

from ..core.errors import RefusedError
from ..core.decide import MIN_MATCHES, decide, stepper
from ..core.estimate import CHOICES, estimate_outputs
from ..core.match.overlap import align_overlap
from ..core.verify import require_accepted
from .base import SemregAlgorithm, progress_for
from .qgis_io import crs_strings, matches_from_source, optional_raster_file
from .styles import load_styled, style_residuals



class EstimateTransformAlgorithm(SemregAlgorithm):
    NAME = "estimatetransform"
    DISPLAY = "Estimate transform"
    HELP = ("Stage 5. Fits the transform that maps point-cloud coordinates onto the ortho "
            "(X = a·x + b·y + e, Y = c·x + d·y + f) by least squares on the matches, around a "
            "local origin so large map coordinates lose no precision. Writes the transform "
            "JSON (with residual statistics, standard errors, the decomposition into scales, "
            "rotation and shear, and warnings), the residual vectors and a QGIS Georeferencer "
            ".points file of the matches used. With the two semantic rasters, the transform "
            "is verified against all the markings of the overlap; a failed verification (or "
            "a doubtful one, unless accepted; without the rasters it cannot be verified and "
            "is doubtful) writes no transform and says why. With the rasters, when the matches "
            "are fewer than 6 or their transform is not accepted, the alignment of the whole "
            "overlap is refined on the windows and verified in its place (it must then set "
            "itself apart from the search's other hypotheses); the better verdict stands, and "
            "the residuals and .points file then list the windows.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterFeatureSource("INPUT", self.tr("Matches"),
                                              [QgsProcessing.SourceType.TypeVectorLine]),
          "Matches, normally the kept ones from semreg:filtermatches.")
        p(QgsProcessingParameterBoolean("ONLY_KEPT", self.tr("Use only kept matches"), True),
          "Skip features whose status is 'rejected' (for a layer that holds both).")
        p(QgsProcessingParameterEnum("MODEL", self.tr("Transform model"), CHOICES,
                                     defaultValue=0),
          "auto (default): the affine only where the matches cover an area (spread ratio "
          "0.4 or more) and predict each half of themselves from the other half at least "
          "5 % better with it, else the similarity. Matches along a single road lie in a "
          "thin strip: an affine fitted on them tilts its cross-road terms with the "
          "markings' small segmentation biases and errs more the farther from the road it "
          "is used. Or affine (6 parameters, the paper's), similarity (4: shift, rotation, "
          "one scale) or translation (2).")
        for name, label, what in (("REFERENCE_SEMANTIC", "Reference semantic raster", "ortho"),
                                  ("TARGET_SEMANTIC", "Target semantic raster", "intensity")):
            p(QgsProcessingParameterRasterLayer(name, self.tr(label), optional=True),
              f"Class raster of the {what} from semreg:segmentmarkings. With both given, the "
              "fit is refined to sub-pixel accuracy: keypoints sit on whole pixels, so the "
              "matches lean towards the alignment they were found through; ECC aligns the two "
              "sensors' paint window by window (2.5 m, overlapping by half) through the fitted "
              "transform, each window counting in the directions its paint fixes, and the "
              "transform is fitted again on the window centres (with MODEL auto: an affine "
              "drawn towards the similarity).")
        p(QgsProcessingParameterRasterLayer("TARGET", self.tr("Target raster (intensity)"),
                                            optional=True),
          "The point cloud's intensity raster: with it, the refinement compares only the "
          "cells the point cloud covers (a marking the drive half saw would pull a window).")
        p(QgsProcessingParameterNumber("MAX_OFFSET", self.tr("Largest expected offset (m)"),
                                       QgsProcessingParameterNumber.Type.Double, 3.0,
                                       minValue=0.0),
          "The prior of the verification's search over the whole overlap: the point cloud's "
          "largest shift at the centre of its data.")
        p(QgsProcessingParameterNumber("MAX_ROTATION", self.tr("Largest rotation (°)"),
                                       QgsProcessingParameterNumber.Type.Double, 30.0,
                                       minValue=0.0, maxValue=90.0),
          "... and its largest rotation about that centre.")
        p(QgsProcessingParameterBoolean("ACCEPT_DOUBTFUL", self.tr("Accept a doubtful "
                                                                   "transform"), False),
          "Write a transform the verification doubts (or could not verify, without the "
          "semantic rasters), after checking it yourself. A failed one is never written.")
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
        for name, label in (("RMSE_2D", "RMSE 2D (m)"), ("N_MATCHES", "Matches used"),
                            ("REFINE_WINDOWS", "Windows of the refinement (0: not refined)")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputString("WARNINGS", self.tr("Warnings")))
        self.addOutput(QgsProcessingOutputString("VERDICT", self.tr("Verification verdict")))

    def run_stage(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, "INPUT", context)
        matches = matches_from_source(
            source, only_kept=self.parameterAsBool(parameters, "ONLY_KEPT", context))
        model = CHOICES[self.parameterAsEnum(parameters, "MODEL", context)]
        semantic = [optional_raster_file(self, parameters, n, context)
                    for n in ("REFERENCE_SEMANTIC", "TARGET_SEMANTIC")]
        alignment = coverage = None
        progress = progress_for(feedback)
        if all(semantic):
            coverage = optional_raster_file(self, parameters, "TARGET", context)
            alignment = self._alignment(parameters, context, semantic, coverage,
                                        progress.sub(0.0, 0.5), feedback)
        decision = decide(matches, alignment, semantic if all(semantic) else None, model=model,
                          coverage=coverage, too_few=_too_few(matches) if all(semantic) else None,
                          stage=stepper(progress.sub(0.5, 1.0)))
        fit, refinement, verification = decision.fit, decision.refinement, decision.verification
        matches = decision.pairs
        feedback.pushInfo(refinement.get("note") or
                          f"refined on {refinement['aligned']} windows: the transform moved "
                          f"by up to {refinement['change']:.4f} m")
        if verification.get("source") == "alignment":
            feedback.pushInfo("the matches were too few or not accepted: the transform comes "
                              "from the alignment of the whole overlap, refined on the windows")
        for reason in verification["reasons"]:
            feedback.reportError(reason, fatalError=False)
        require_accepted(verification,
                         self.parameterAsBool(parameters, "ACCEPT_DOUBTFUL", context))
        crs, wkt = crs_strings(source.sourceCrs())
        out = {"TRANSFORM": self.parameterAsFileOutput(parameters, "TRANSFORM", context),
               "RESIDUALS": self.parameterAsOutputLayer(parameters, "RESIDUALS", context) or None,
               "POINTS": self.parameterAsFileOutput(parameters, "POINTS", context) or None}
        doc = estimate_outputs(fit, matches, crs, wkt, out["TRANSFORM"], out["RESIDUALS"],
                               out["POINTS"], {"matches_layer": source.sourceName(),
                                                "refinement": refinement,
                                                "verification": verification})
        for w in fit.warnings:
            feedback.reportError(w, fatalError=False)
        if out["RESIDUALS"]:
            load_styled(context, out["RESIDUALS"], "residuals", style_residuals)
        feedback.pushInfo(f"{model} from {len(matches)} matches: RMSE "
                          f"{doc['residuals']['rmse_2d']:.4f} m")
        out.update({"RMSE_2D": doc["residuals"]["rmse_2d"], "N_MATCHES": len(matches),
                    "REFINE_WINDOWS": refinement["aligned"] if refinement["applied"] else 0,
                    "WARNINGS": "; ".join(fit.warnings), "VERDICT": verification["verdict"]})
        return out

    def _alignment(self, parameters, context, semantic, coverage, progress, feedback):
        """The whole-overlap alignment the verification compares with; None (and a warning)
        when one side has too few markings."""
        try:
            return align_overlap(
                *semantic, coverage,
                max_offset=self.parameterAsDouble(parameters, "MAX_OFFSET", context),
                max_rotation=self.parameterAsDouble(parameters, "MAX_ROTATION", context),
                progress=progress)
        except RefusedError as exc:
            feedback.reportError(str(exc), fatalError=False)
            return None


def _too_few(matches):
    """The refusal a layer of too few matches earns when the semantic rasters are given
    (None when there are enough): the alignment of the whole overlap is then tried."""
    if len(matches) >= MIN_MATCHES:
        return None
    return RefusedError(f"the matches layer holds {len(matches)} matches; at least "
                        f"{MIN_MATCHES} are needed to fit a transform worth refining, and the "
                        "alignment of the whole overlap did not stand in. Add control points "
                        "by hand (the control-point editor)")
