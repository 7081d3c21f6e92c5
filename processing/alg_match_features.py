"""semreg:matchfeatures — keypoint matches from the point-cloud raster to the ortho."""
import json

from qgis.core import (QgsProcessing, QgsProcessingOutputNumber, QgsProcessingOutputString,
                       QgsProcessingParameterEnum, QgsProcessingParameterFile,
                       QgsProcessingParameterNumber, QgsProcessingParameterRasterLayer,
                       QgsProcessingParameterVectorDestination)

from ..core.match import MATCH_ON, METHODS, match_features
from ..core.matches import write_matches
from .base import SemregAlgorithm, progress_for
from .qgis_io import crs_strings, optional_raster_file, raster_file
from .styles import load_styled, style_matches

Number = QgsProcessingParameterNumber.Type


class MatchFeaturesAlgorithm(SemregAlgorithm):
    NAME = "matchfeatures"
    DISPLAY = "Match features"
    HELP = ("Stage 3. Finds tie points between the point cloud's intensity raster (target) and "
            "the orthophoto (reference). Both are resampled to one cell size over their "
            "overlap, so a difference in resolution does not matter, and matched window by "
            "window: each window pair is the same map window in both rasters. By default the "
            "semantic rasters of semreg:segmentmarkings are matched, drawn alike for both "
            "sensors (each class one grey level on black), with XFeat + LighterGlue; windows "
            "without markings are skipped. First the target's rotation (up to ±30° by default, "
            "beyond the paper's 15° limit) and offset are found by correlating all the "
            "markings of both semantic rasters over the whole overlap, so a repeated pattern "
            "cannot outvote the rest; every window is then matched with the target "
            "pre-aligned, and per window only the matches that agree on one residual near the "
            "alignment are kept (this removes matches off by one stripe of a crossing). "
            "Output: match lines from target to reference point "
            "with the class at each end (for semreg:filtermatches).")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterRasterLayer("REFERENCE", self.tr("Reference raster (ortho)")),
          "The UAV orthophoto (RGB) the point cloud is registered to.")
        p(QgsProcessingParameterRasterLayer("TARGET", self.tr("Target raster (intensity)")),
          "The point cloud's ground-intensity raster from semreg:rasterizepointcloud, in the "
          "ortho's CRS.")
        p(QgsProcessingParameterRasterLayer("REFERENCE_SEMANTIC",
                                            self.tr("Reference semantic raster"), optional=True),
          "Class raster of the ortho from semreg:segmentmarkings (0 = background). Needed to "
          "match on semantic images; otherwise it gives each match its class.")
        p(QgsProcessingParameterRasterLayer("TARGET_SEMANTIC",
                                            self.tr("Target semantic raster"), optional=True),
          "Class raster of the intensity raster from semreg:segmentmarkings.")
        p(QgsProcessingParameterEnum("METHOD", self.tr("Method"), list(METHODS), defaultValue=0),
          "xfeat_lighterglue: fast learned detector + matcher (default); aliked_lightglue: "
          "slower, more accurate; sift_flann, rootsift_flann: the paper's hand-crafted "
          "baselines; custom_onnx: your own detector and matcher files (below).")
        p(QgsProcessingParameterEnum("MATCH_ON", self.tr("Match on"), list(MATCH_ON),
                                     defaultValue=0),
          "semantic: the class images (robust across sensors); original: the ortho's "
          "luminance against the stretched intensity, for comparison.")
        p(QgsProcessingParameterNumber("CELL_SIZE", self.tr("Common cell size (m)"),
                                       Number.Double, optional=True, minValue=0.001),
          "Both rasters are resampled to this cell for matching. Default: the coarser of "
          "the two rasters' cells.")
        p(QgsProcessingParameterNumber("WINDOW", self.tr("Window size (cells)"), Number.Integer,
                                       1024, minValue=64, maxValue=8192),
          "Edge of the square windows matched at a time (1024 cells: 20 m at 2 cm).")
        p(QgsProcessingParameterNumber("OVERLAP", self.tr("Window overlap (cells)"),
                                       Number.Integer, 128, minValue=0),
          "Least overlap of neighbouring windows, so markings on a window edge are matched "
          "whole in one of them. Less than half the window.")
        p(QgsProcessingParameterNumber("MAX_OFFSET", self.tr("Largest expected offset (m)"),
                                       Number.Double, 3.0, minValue=0.01),
          "The point cloud's largest shift at the centre of its data: the alignment is "
          "searched within it, and a match farther than this from where the alignment puts "
          "it is dropped, however good its score.")
        p(QgsProcessingParameterNumber("MAX_ROTATION", self.tr("Largest rotation (°)"),
                                       Number.Double, 30.0, minValue=0.0, maxValue=90.0),
          "The alignment is searched over target rotations up to ± this angle about the "
          "centre of its data (beyond the learned matchers' 15° limit). 0: no rotation.")
        p(QgsProcessingParameterNumber("CONSISTENCY", self.tr("Consistency tolerance (m)"),
                                       Number.Double, optional=True, minValue=0.0),
          "Per window, keep the matches within this distance of the residual most matches "
          "agree on after the alignment. Default: 4 cells. 0 turns it off.",
          advanced=True)
        p(QgsProcessingParameterNumber("MIN_SCORE", self.tr("Least match score"), Number.Double,
                                       0.1, minValue=0.0, maxValue=1.0),
          "Matches scoring below this (matcher confidence, or SIFT's ratio-test margin) are "
          "dropped.", advanced=True)
        p(QgsProcessingParameterNumber("MAX_KEYPOINTS", self.tr("Keypoints per image"),
                                       Number.Integer, 0, minValue=0, maxValue=8192),
          "The strongest keypoints kept per window image; fewer is faster (the learned "
          "matchers' time grows with the square). 0: the method's default (1536 learned, "
          "4096 SIFT).", advanced=True)
        p(QgsProcessingParameterNumber("MIN_MARKING_SHARE", self.tr("Least marking share"),
                                       Number.Double, 0.002, minValue=0.0, maxValue=1.0),
          "A window is skipped when a semantic raster marks less than this share of its "
          "cells on either side.", advanced=True)
        p(QgsProcessingParameterFile("DETECTOR_MODEL", self.tr("Custom detector (ONNX)"),
                                     extension="onnx", optional=True),
          "custom_onnx: keypoint detector with input 'image' [1,C,H,W] (float, 0..1) and "
          "outputs 'keypoints' [1,N,2] (pixels), 'scores' [1,N], 'descriptors' [1,N,D].")
        p(QgsProcessingParameterFile("MATCHER_MODEL", self.tr("Custom matcher (ONNX)"),
                                     extension="onnx", optional=True),
          "custom_onnx: matcher with inputs 'kpts0', 'kpts1' (normalised as LightGlue does), "
          "'desc0', 'desc1' and outputs 'matches0' [K,2] + 'mscores0' [K], or the SuperGlue "
          "form 'matches0' [1,M] + 'matching_scores0' [1,M].")
        out = QgsProcessingParameterVectorDestination(
            "OUTPUT", self.tr("Matches"), QgsProcessing.SourceType.TypeVectorLine)
        out.setSupportsNonFileBasedOutput(False)
        p(out, "GeoPackage of match lines (target point → reference point) with src_x, src_y, "
               "dst_x, dst_y, score, src_class, dst_class and method.")
        for name, label in (("N_MATCHES", "Matches"), ("WINDOWS", "Windows matched"),
                            ("WINDOWS_SKIPPED", "Windows skipped (no markings)"),
                            ("ROTATION_DEG", "Rotation found (°, target → reference)")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputString("SUMMARY", self.tr("Summary (JSON)")))

    def run_stage(self, parameters, context, feedback):
        def given(name):
            return parameters.get(name) not in (None, "")

        def number(name):
            return self.parameterAsDouble(parameters, name, context) if given(name) else None

        matches, summary = match_features(
            raster_file(self, parameters, "REFERENCE", context),
            raster_file(self, parameters, "TARGET", context),
            reference_semantic=optional_raster_file(self, parameters, "REFERENCE_SEMANTIC",
                                                    context),
            target_semantic=optional_raster_file(self, parameters, "TARGET_SEMANTIC", context),
            method=METHODS[self.parameterAsEnum(parameters, "METHOD", context)],
            match_on=MATCH_ON[self.parameterAsEnum(parameters, "MATCH_ON", context)],
            cell_size=number("CELL_SIZE"),
            window=self.parameterAsInt(parameters, "WINDOW", context),
            overlap=self.parameterAsInt(parameters, "OVERLAP", context),
            max_offset=self.parameterAsDouble(parameters, "MAX_OFFSET", context),
            max_rotation=self.parameterAsDouble(parameters, "MAX_ROTATION", context),
            consistency=number("CONSISTENCY"),
            min_score=self.parameterAsDouble(parameters, "MIN_SCORE", context),
            min_marking_share=self.parameterAsDouble(parameters, "MIN_MARKING_SHARE", context),
            max_keypoints=self.parameterAsInt(parameters, "MAX_KEYPOINTS", context) or None,
            detector_model=self.parameterAsFile(parameters, "DETECTOR_MODEL", context) or None,
            matcher_model=self.parameterAsFile(parameters, "MATCHER_MODEL", context) or None,
            progress=progress_for(feedback))
        output = self.parameterAsOutputLayer(parameters, "OUTPUT", context)
        crs = self.parameterAsRasterLayer(parameters, "REFERENCE", context).crs()
        write_matches(output, matches, crs_strings(crs)[1])
        load_styled(context, output, "matches", style_matches)
        self._report(feedback, summary)
        return {"OUTPUT": output, "N_MATCHES": summary["matches"],
                "WINDOWS": summary["windows_matched"],
                "WINDOWS_SKIPPED": summary["windows_skipped"],
                "ROTATION_DEG": summary["rotation_deg"], "SUMMARY": json.dumps(summary)}

    def _report(self, feedback, summary):
        feedback.pushInfo(
            f"{summary['matches']} matches ({summary['method']} on {summary['match_on']} "
            f"images, cell {summary['cell_size']:g}) from {summary['windows_matched']} of "
            f"{summary['windows']} windows; rotation {summary['rotation_deg']:.2f}°; dropped "
            f"{summary['dropped']}; {summary['seconds']['per_window']:.2f} s per window pair")
        if not summary["aligned"]:
            feedback.pushWarning(f"no alignment: {summary['alignment_note']}")
        if summary["matches"] == 0:
            feedback.pushWarning("no matches: check that both rasters show the same markings "
                                 "and that the largest expected offset is large enough")
