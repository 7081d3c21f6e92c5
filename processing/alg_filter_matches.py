"""semreg:filtermatches — semantic constraint, prior and RANSAC; rejected matches keep a reason."""
import json

from qgis.core import (QgsProcessing, QgsProcessingOutputNumber, QgsProcessingOutputString,
                       QgsProcessingParameterBoolean, QgsProcessingParameterEnum,
                       QgsProcessingParameterFeatureSource, QgsProcessingParameterNumber,
                       QgsProcessingParameterVectorDestination)

from ..core.estimate import CHOICES
from ..core.filter import POOR_ANCHORS, filter_matches
from ..core.matches import write_matches
from .base import SemregAlgorithm
from .qgis_io import crs_strings, matches_from_source
from .styles import load_styled, style_matches

REASONS = ("semantic", "poor_class", "prior", "ransac")


class FilterMatchesAlgorithm(SemregAlgorithm):
    NAME = "filtermatches"
    DISPLAY = "Filter matches"
    HELP = ("Stage 4. Rejects wrong matches, each with its reason: 'semantic' when the two ends "
            "carry different marking classes, 'poor_class' for classes that make poor anchors "
            "(long lines) when asked, 'prior' when the ends are farther apart than the point "
            "cloud's error can be, and 'ransac' when off the consensus transform. Writes the "
            "kept and the rejected matches as two layers.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterFeatureSource("INPUT", self.tr("Matches"),
                                              [QgsProcessing.SourceType.TypeVectorLine]),
          "Match lines from semreg:matchfeatures (fields src_x, src_y, dst_x, dst_y, score, "
          "src_class, dst_class, method).")
        p(QgsProcessingParameterBoolean("SEMANTIC", self.tr("Semantic constraint"), True),
          "Drop a match whose two ends carry different classes (the paper's constraint).")
        p(QgsProcessingParameterBoolean("DROP_POOR", self.tr("Drop poor-anchor classes"), False),
          "Also drop matches on long lines (edge, directional restriction and no-parking "
          "lines), whose points slide along the line.")
        p(QgsProcessingParameterNumber("MAX_OFFSET", self.tr("Largest expected offset (m)"),
                                       QgsProcessingParameterNumber.Type.Double, 3.0,
                                       minValue=0.0),
          "The point cloud's largest shift at the centre of the matches: a match longer than "
          "this and the rotation below allow cannot be right, whatever its score. 0 turns "
          "the test off.")
        p(QgsProcessingParameterNumber("MAX_ROTATION", self.tr("Largest rotation (°)"),
                                       QgsProcessingParameterNumber.Type.Double, 30.0,
                                       minValue=0.0, maxValue=90.0),
          "The point cloud's largest rotation about that centre: a match at distance r from "
          "it may be longer than the offset by what this rotation moves a point at r.")
        p(QgsProcessingParameterNumber("THRESHOLD", self.tr("RANSAC threshold (m)"),
                                       QgsProcessingParameterNumber.Type.Double, 0.1,
                                       minValue=0.001),
          "Largest distance to the consensus transform for a match to be kept, in map units. "
          "About five cells: 0.1 m at 2 cm, 1 m at 0.2 m.")
        p(QgsProcessingParameterEnum("MODEL", self.tr("Transform model"), CHOICES,
                                     defaultValue=0),
          "Model RANSAC fits: auto (default) and affine fit the affine (6 parameters), the "
          "most tolerant, so no true match is lost before semreg:estimatetransform chooses "
          "the model; similarity (4) or translation (2).")
        for name, label in (("KEPT", "Kept matches"), ("REJECTED", "Rejected matches")):
            dest = QgsProcessingParameterVectorDestination(
                name, self.tr(label), QgsProcessing.SourceType.TypeVectorLine)
            dest.setSupportsNonFileBasedOutput(False)
            p(dest, f"GeoPackage of the {label.lower()}, with status, reason and residual.")
        self.addOutput(QgsProcessingOutputNumber("N_KEPT", self.tr("Kept")))
        self.addOutput(QgsProcessingOutputNumber("N_REJECTED", self.tr("Rejected")))
        for reason in REASONS:
            self.addOutput(QgsProcessingOutputNumber(f"N_{reason.upper()}",
                                                     self.tr(f"Rejected: {reason}")))
        self.addOutput(QgsProcessingOutputString("COUNTS", self.tr("Counts (JSON)")))

    def run_stage(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, "INPUT", context)
        matches = matches_from_source(source)
        max_offset = self.parameterAsDouble(parameters, "MAX_OFFSET", context)
        result = filter_matches(
            matches, semantic=self.parameterAsBool(parameters, "SEMANTIC", context),
            drop_classes=POOR_ANCHORS if self.parameterAsBool(parameters, "DROP_POOR", context)
            else (), max_offset=max_offset or None,
            max_rotation=self.parameterAsDouble(parameters, "MAX_ROTATION", context),
            threshold=self.parameterAsDouble(parameters, "THRESHOLD", context),
            model=CHOICES[self.parameterAsEnum(parameters, "MODEL", context)])
        matches.status = ["kept" if k else "rejected" for k in result.kept]
        matches.reason = result.reason
        matches.residual = result.residual
        _, wkt = crs_strings(source.sourceCrs())
        out = {}
        for name, mask in (("KEPT", result.kept), ("REJECTED", ~result.kept)):
            out[name] = self.parameterAsOutputLayer(parameters, name, context)
            write_matches(out[name], matches.subset(mask), wkt)
            load_styled(context, out[name], name.lower() + " matches", style_matches)
        feedback.pushInfo(f"kept {result.counts['kept']} of {result.counts['total']} matches; "
                          f"rejected by reason: {result.counts['by_reason']}")
        out.update({"N_KEPT": result.counts["kept"], "N_REJECTED": result.counts["rejected"],
                    "COUNTS": json.dumps(result.counts)})
        for reason in REASONS:
            out[f"N_{reason.upper()}"] = result.counts["by_reason"].get(reason, 0)
        return out
