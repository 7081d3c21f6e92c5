"""semreg:segmentmarkings — semantic raster and marking polygons of an ortho or intensity raster."""
import json

from qgis.core import (QgsProcessing, QgsProcessingOutputNumber, QgsProcessingOutputString,
                       QgsProcessingParameterEnum, QgsProcessingParameterFile,
                       QgsProcessingParameterNumber, QgsProcessingParameterRasterDestination,
                       QgsProcessingParameterRasterLayer, QgsProcessingParameterVectorDestination)

from ..core.segment import METHODS, SENSORS, segment_markings
from .base import SemregAlgorithm, progress_for
from .qgis_io import raster_file
from .styles import load_styled, style_markings

Number = QgsProcessingParameterNumber.Type


class SegmentMarkingsAlgorithm(SemregAlgorithm):
    NAME = "segmentmarkings"
    DISPLAY = "Segment road markings"
    HELP = ("Stage 2. Finds road markings in a UAV orthophoto or in a LiDAR ground-intensity "
            "raster (from semreg:rasterizepointcloud) and writes a semantic raster (one byte "
            "per pixel: the class id of the plugin's 13-class table, 0 = background, with a "
            "colour table) on the input's grid, and the marking polygons with class_id, "
            "class_name, score and area. 'classical' needs no model: paint is extracted as "
            "thin bright strokes against the local background (robust to shadows and "
            "intensity falloff) and each marking is classified from its shape in metres. "
            "'learned' runs the plugin's own small network (a U-Net shipped in models/, trained "
            "on randomized synthetic roads of many marking standards; no model file needed): "
            "better than classical on crossings and edge lines, worse on arrows and dashed "
            "lanes, with more false positives (README, Stage 2). 'onnx' runs a YOLOv8/YOLO11-"
            "seg instance-segmentation model exported to ONNX on overlapping tiles and "
            "stitches markings across tile edges; a class map (JSON: "
            "model label name or id → class name) translates the model's labels.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterRasterLayer("INPUT", self.tr("Raster (ortho or intensity)")),
          "RGB orthophoto, or the intensity GeoTIFF of semreg:rasterizepointcloud (band 1 "
          "intensity, band 2 point count).")
        p(QgsProcessingParameterEnum("METHOD", self.tr("Method"), list(METHODS), defaultValue=0),
          "classical: training-free paint extraction and shape rules; onnx: a YOLO-seg model "
          "(give its file below); learned: the shipped markings network (or another of its "
          "kind given as the model).")
        p(QgsProcessingParameterEnum("SENSOR", self.tr("Sensor"), list(SENSORS), defaultValue=0),
          "What the raster shows. auto: three or more bands make an ortho, one or two an "
          "intensity raster.")
        p(QgsProcessingParameterFile("MODEL", self.tr("ONNX model"), extension="onnx",
                                     optional=True),
          "YOLOv8/YOLO11-seg ONNX export (input 'images' 1×3×H×W, outputs 'output0' and "
          "'output1'); needed by the onnx method. With learned: optional, a network written by "
          "the plugin's tools/train_segmenter.py in place of the shipped one.")
        p(QgsProcessingParameterFile("CLASS_MAP", self.tr("Class map (JSON)"), extension="json",
                                     optional=True),
          "JSON object from the model's label names (or ids) to the plugin's class names; "
          "labels mapped to null are dropped. Default: labels named like the plugin's classes.")
        p(QgsProcessingParameterNumber("CONF", self.tr("Confidence threshold"), Number.Double,
                                       0.25, minValue=0.0, maxValue=1.0),
          "onnx: detections scoring below this are dropped.")
        p(QgsProcessingParameterNumber("IOU", self.tr("NMS IoU threshold"), Number.Double, 0.5,
                                       minValue=0.0, maxValue=1.0),
          "onnx: of two same-class detections overlapping more than this, the weaker is "
          "dropped.")
        p(QgsProcessingParameterNumber("TILE", self.tr("Tile size (px)"), Number.Integer, 0,
                                       minValue=0),
          "Edge of the windows the raster is processed in. 0: the model's input size (onnx), "
          "2048 px (classical) or 1024 px (learned), plus the overlap.", advanced=True)
        p(QgsProcessingParameterNumber("OVERLAP", self.tr("Tile overlap (px)"), Number.Integer,
                                       -1, minValue=-1),
          "Pixels neighbouring windows share, so markings across a window edge come out whole. "
          "-1: a quarter of the tile (onnx), or 8 m (classical) or 6 m (learned) of context.",
          advanced=True)
        p(QgsProcessingParameterRasterDestination("OUTPUT", self.tr("Semantic raster")),
          "GeoTIFF, uint8 class id per pixel (0 = background), on the input's grid.")
        polygons = QgsProcessingParameterVectorDestination(
            "POLYGONS", self.tr("Marking polygons"), QgsProcessing.SourceType.TypeVectorPolygon)
        polygons.setSupportsNonFileBasedOutput(False)
        p(polygons, "GeoPackage of the markings: class_id, class_name, score, area (m²).")
        self.addOutput(QgsProcessingOutputNumber("N_MARKINGS", self.tr("Markings")))
        self.addOutput(QgsProcessingOutputString("SENSOR_USED", self.tr("Sensor used")))
        self.addOutput(QgsProcessingOutputString("CLASS_COUNTS", self.tr("Markings per class "
                                                                         "(JSON)")))

    def run_stage(self, parameters, context, feedback):
        overlap = self.parameterAsInt(parameters, "OVERLAP", context)
        model = self.parameterAsFile(parameters, "MODEL", context) or None
        class_map = self.parameterAsFile(parameters, "CLASS_MAP", context) or None
        output = self.parameterAsOutputLayer(parameters, "OUTPUT", context)
        polygons = self.parameterAsOutputLayer(parameters, "POLYGONS", context)
        summary = segment_markings(
            raster_file(self, parameters, "INPUT", context), output, polygons,
            method=METHODS[self.parameterAsEnum(parameters, "METHOD", context)],
            sensor=SENSORS[self.parameterAsEnum(parameters, "SENSOR", context)],
            model=model, class_map=class_map,
            conf=self.parameterAsDouble(parameters, "CONF", context),
            iou=self.parameterAsDouble(parameters, "IOU", context),
            tile=self.parameterAsInt(parameters, "TILE", context) or None,
            overlap=None if overlap < 0 else overlap, progress=progress_for(feedback))
        load_styled(context, polygons, "marking polygons", style_markings)
        feedback.pushInfo(f"{summary['markings']} markings ({summary['sensor']}, "
                          f"{summary['method']}): {summary['by_class']}")
        return {"OUTPUT": output, "POLYGONS": polygons, "N_MARKINGS": summary["markings"],
                "SENSOR_USED": summary["sensor"], "CLASS_COUNTS": json.dumps(summary["by_class"])}
