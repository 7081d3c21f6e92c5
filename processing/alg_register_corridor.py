"""semreg:registercorridor — a whole drive registered segment by segment into one smooth
correction along it (core/corridor), optionally applied to the drive's tiles."""
import os

from qgis.core import (QgsProcessing, QgsProcessingMultiStepFeedback,
                       QgsProcessingOutputFile, QgsProcessingOutputMultipleLayers,
                       QgsProcessingOutputNumber, QgsProcessingOutputRasterLayer,
                       QgsProcessingOutputString,
                       QgsProcessingParameterBoolean, QgsProcessingParameterCrs,
                       QgsProcessingParameterEnum,
                       QgsProcessingParameterFolderDestination,
                       QgsProcessingParameterMultipleLayers, QgsProcessingParameterNumber,
                       QgsProcessingParameterRasterLayer, QgsProcessingParameterString)

from ..core.apply_corridor import apply_corridor_to_files
from ..core.corridor.correction import read_corridor_json
from ..core.corridor.engine import ENGINES
from ..core.corridor.run import CorridorRunParams, register_corridor
from ..core.pipeline import RegisterParams
from .base import SemregAlgorithm, progress_for
from .qgis_io import raster_file

Number = QgsProcessingParameterNumber.Type


class RegisterCorridorAlgorithm(SemregAlgorithm):
    NAME = "registercorridor"
    DISPLAY = "Register a whole drive (corridor)"
    HELP = ("Registers a drive whose error drifts along it: the drive is cut into segments by "
            "GPS time (or along its main axis when the points carry no time), each segment is "
            "registered against the ortho window it touches with the full chain and its "
            "verification; then one correction is fitted to the paint windows of all trusted "
            "segments together: a heading error and a shift of the drive at a knot per "
            "segment and one at each join, linear in GPS time between knots. A segment "
            "its verification refused (repeated markings) between trusted neighbours is "
            "registered once more, within 0.3 m of where they place it. Segments "
            "that were refused or disagree with their neighbours have no say in it: they are "
            "bridged from the trusted ones and flagged; where such a segment shows lines near "
            "trusted ones and they agree, its lines still fix the correction across the road, "
            "never along it. Segments run as Dask tasks (a local "
            "cluster, or an existing one); a rerun into the same folder skips finished "
            "segments. Writes corridor.json, "
            "corridor_shift.tif (the correction per place: bands dx and dy in metres, in the "
            "ortho's CRS, nodata away from the drive), segments.json, corridor_manifest.json, "
            "corridor_report.html (the drift plot) and one folder per segment.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        d, r = CorridorRunParams(), RegisterParams(max_rotation=5.0)
        p = self.addHelpedParameter
        p(QgsProcessingParameterRasterLayer("ORTHO", self.tr("Orthophoto (reference)")),
          "The UAV ortho: a GeoTIFF or a VRT over its tiles (only the tiles under a segment "
          "are read).")
        p(QgsProcessingParameterMultipleLayers("POINTCLOUDS", self.tr("Drive tiles (LAS/LAZ)"),
                                               QgsProcessing.SourceType.TypeFile),
          "Every LAS/LAZ tile of the drive, all in one CRS: the ortho's, or another one "
          "(a national grid), whose points are then moved into the ortho's CRS with PROJ as "
          "they are read; the correction is in the ortho's CRS.")
        p(QgsProcessingParameterCrs("CRS", self.tr("Point-cloud CRS (override)"), optional=True),
          "The tiles' CRS, for files that do not carry one (or carry a wrong one).",
          advanced=True)
        p(QgsProcessingParameterFolderDestination("OUTPUT_FOLDER", self.tr("Output folder")),
          "Folder for the corridor products; a rerun into it skips finished segments.")
        p(QgsProcessingParameterNumber("SEGMENT_LENGTH", self.tr("Segment length (m)"),
                                       Number.Double, d.segment_length, minValue=5.0),
          "Metres of path per segment: short enough that the error is nearly linear within "
          "one, long enough to hold several markings.")
        p(QgsProcessingParameterNumber("CELL_SIZE", self.tr("Cell size (m)"), Number.Double,
                                       optional=True, minValue=0.001),
          "Cell size of the intensity rasters and of matching. Default: the ortho's pixel "
          "size.")
        p(QgsProcessingParameterNumber("MAX_OFFSET", self.tr("Largest expected offset (m)"),
                                       Number.Double, r.max_offset, minValue=0.1),
          "Upper bound of the drive's position error anywhere along it.")
        p(QgsProcessingParameterNumber("MAX_ROTATION", self.tr("Largest rotation (°)"),
                                       Number.Double, r.max_rotation, minValue=0.0,
                                       maxValue=90.0),
          "Upper bound of a segment's rotation (the heading error) searched before matching.")
        p(QgsProcessingParameterBoolean("ACCEPT_DOUBTFUL", self.tr("Trust doubtful segments"),
                                        False),
          "Use segments whose verification is doubtful as they are (else they are bridged "
          "from their neighbours and flagged).")
        p(QgsProcessingParameterNumber("MAX_JUMP", self.tr("Largest disagreement with "
                                                           "neighbours (m)"),
                                       Number.Double, d.max_jump, minValue=0.01),
          "A segment moving its centre farther than this from what its trusted neighbours "
          "say is bridged and flagged.", advanced=True)
        p(QgsProcessingParameterEnum("ENGINE", self.tr("Engine"), list(ENGINES),
                                     defaultValue=0),
          "auto: Dask when it is installed, else one segment after the other; dask; "
          "sequential.")
        p(QgsProcessingParameterNumber("WORKERS", self.tr("Dask workers"), Number.Integer,
                                       d.workers, minValue=0),
          "Worker processes of the local cluster (one thread each); 0: the machine's cores.")
        p(QgsProcessingParameterString("SCHEDULER", self.tr("Dask scheduler address"), "",
                                       optional=True),
          "Address of an existing Dask scheduler (e.g. tcp://10.0.0.5:8786) to run the "
          "segments on instead of a local cluster; its workers must reach the files.")
        p(QgsProcessingParameterBoolean("WRITE_REGISTERED", self.tr("Write corrected LAZ"),
                                        False),
          "Also write corrected copies of the tiles into ‹folder›/registered.")
        p(QgsProcessingParameterNumber("SHIFT_CELL", self.tr("Shift field cell size (m)"),
                                       Number.Double, d.shift_cell, minValue=0.01),
          "Cell size of corridor_shift.tif, the correction per place (the correction changes "
          "over tens of metres, so a metre is plenty).", advanced=True)
        p(QgsProcessingParameterNumber("SHIFT_BUFFER", self.tr("Shift field reach (m)"),
                                       Number.Double, d.shift_buffer, minValue=0.1),
          "How far either side of the drive's path the shift field has values; farther "
          "cells are nodata.", advanced=True)
        for name, label in (("CORRIDOR", "Corridor correction (JSON)"),
                            ("SEGMENTS", "Segment results (JSON)"),
                            ("MANIFEST", "Corridor manifest"),
                            ("REPORT", "Drift plot and segments (HTML)")):
            self.addOutput(QgsProcessingOutputFile(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputRasterLayer("SHIFT_FIELD",
                                                      self.tr("Correction as a shift field")))
        for name, label in (("N_SEGMENTS", "Segments"), ("N_TRUSTED", "Trusted segments"),
                            ("N_SKIPPED", "Segments skipped (finished before)")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputString("FLAGGED", self.tr("Flagged segments")))
        self.addOutput(QgsProcessingOutputMultipleLayers("REGISTERED",
                                                         self.tr("Corrected tiles")))

    def run_stage(self, parameters, context, feedback):
        apply = self.parameterAsBool(parameters, "WRITE_REGISTERED", context)
        steps = QgsProcessingMultiStepFeedback(2 if apply else 1, feedback)
        params = self._params(parameters, context)
        folder = self.parameterAsString(parameters, "OUTPUT_FOLDER", context)
        tiles = self.parameterAsFileList(parameters, "POINTCLOUDS", context)
        paths, manifest = register_corridor(raster_file(self, parameters, "ORTHO", context),
                                            tiles, folder, params, progress_for(steps),
                                            log=feedback.pushInfo)
        corridor = read_corridor_json(paths["corridor"])
        flagged = corridor.extra["flagged_segments"]
        for knot in corridor.knots:
            if knot["bridged"] and "edge" not in knot:     # once per segment
                across = (f" (across the road, {knot['windows']} windows of its own)"
                          if knot.get("across_only") else "")
                feedback.reportError(f"segment {knot['segment']} bridged from its neighbours"
                                     f"{across}: {knot['reason']}", fatalError=False)
        out = {"OUTPUT_FOLDER": folder, "CORRIDOR": paths["corridor"],
               "SEGMENTS": paths["segments"], "MANIFEST": paths["manifest"],
               "REPORT": paths["report"], "SHIFT_FIELD": paths["shift_field"],
               "N_SEGMENTS": len(manifest["segments"]),
               "N_TRUSTED": corridor.extra["trusted_segments"],
               "N_SKIPPED": manifest["skipped"], "FLAGGED": ",".join(map(str, flagged)),
               "REGISTERED": []}
        if apply:
            steps.setCurrentStep(1)
            out["REGISTERED"] = apply_corridor_to_files(
                tiles, corridor, os.path.join(folder, "registered"), progress=progress_for(steps))
        return out

    def _params(self, parameters, context):
        number = lambda name: self.parameterAsDouble(parameters, name, context)  # noqa: E731
        cell = number("CELL_SIZE") if parameters.get("CELL_SIZE") not in (None, "") else None
        return CorridorRunParams(
            segment_length=number("SEGMENT_LENGTH"),
            engine=ENGINES[self.parameterAsEnum(parameters, "ENGINE", context)],
            workers=self.parameterAsInt(parameters, "WORKERS", context),
            scheduler=self.parameterAsString(parameters, "SCHEDULER", context).strip(),
            accept_doubtful=self.parameterAsBool(parameters, "ACCEPT_DOUBTFUL", context),
            max_jump=number("MAX_JUMP"),
            shift_cell=number("SHIFT_CELL"), shift_buffer=number("SHIFT_BUFFER"),
            register=RegisterParams(cell_size=cell, crs=self.override_crs(parameters, context),
                                    max_offset=number("MAX_OFFSET"),
                                    max_rotation=number("MAX_ROTATION")))
