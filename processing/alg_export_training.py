"""semreg:exporttrainingtiles — YOLO-seg training tiles from a raster and digitised markings."""
from qgis.core import (QgsProcessing, QgsProcessingOutputFile, QgsProcessingOutputNumber,
                       QgsProcessingParameterEnum, QgsProcessingParameterFeatureSource,
                       QgsProcessingParameterField, QgsProcessingParameterFolderDestination,
                       QgsProcessingParameterNumber, QgsProcessingParameterRasterLayer)

from ..core.segment import export_training_tiles
from ..core.segment.training import IMAGE_FORMATS
from .base import SemregAlgorithm, progress_for
from .qgis_io import raster_file

Number = QgsProcessingParameterNumber.Type
COUNTS = [("N_TILES", "tiles", "Tiles"), ("N_TRAIN", "train", "Training tiles"),
          ("N_VAL", "val", "Validation tiles"), ("N_LABELS", "labels", "Labelled polygons")]


class ExportTrainingTilesAlgorithm(SemregAlgorithm):
    NAME = "exporttrainingtiles"
    DISPLAY = "Export training tiles (YOLO-seg)"
    GROUP = "Data"
    HELP = ("Cuts a raster (ortho or intensity) into square 8-bit RGB image tiles and writes, "
            "for each, a YOLO segmentation label file (class index and the marking polygons "
            "in normalised tile coordinates) from a layer of hand-digitised markings, plus a "
            "dataset.yaml whose names follow the plugin's class table. Train a YOLOv8/YOLO11-"
            "seg model on it, export it to ONNX and use it in semreg:segmentmarkings.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterRasterLayer("INPUT", self.tr("Raster (ortho or intensity)")),
          "The raster to cut. Intensity rasters are stretched to 8 bits (2–98 %) the same way "
          "semreg:segmentmarkings feeds a model.")
        p(QgsProcessingParameterFeatureSource("POLYGONS", self.tr("Digitised markings"),
                                              [QgsProcessing.SourceType.TypeVectorPolygon]),
          "Polygons of road markings in the raster's CRS.")
        p(QgsProcessingParameterField("CLASS_FIELD", self.tr("Class field"),
                                      parentLayerParameterName="POLYGONS"),
          "Field holding each marking's class: a class name of the plugin (e.g. stop_line) or "
          "its id (1–13).")
        p(QgsProcessingParameterNumber("TILE", self.tr("Tile size (px)"), Number.Integer, 640,
                                       minValue=32),
          "Edge of the square tiles, the model's input size (640 for YOLO).")
        p(QgsProcessingParameterNumber("OVERLAP", self.tr("Overlap (px)"), Number.Integer, 64,
                                       minValue=0),
          "Pixels shared by neighbouring tiles.")
        p(QgsProcessingParameterNumber("SPLIT", self.tr("Validation share"), Number.Double, 0.2,
                                       minValue=0.0, maxValue=1.0),
          "Share of the tiles set aside for validation, drawn at random.")
        p(QgsProcessingParameterNumber("SEED", self.tr("Seed"), Number.Integer, 0, minValue=0),
          "Random seed of the train/validation draw.")
        p(QgsProcessingParameterEnum("FORMAT", self.tr("Image format"), list(IMAGE_FORMATS),
                                     defaultValue=0),
          "png (lossless) or jpg (smaller).")
        p(QgsProcessingParameterFolderDestination("OUTPUT_FOLDER", self.tr("Output folder")),
          "New (or empty) folder for images/, labels/ and dataset.yaml.")
        self.addOutput(QgsProcessingOutputFile("DATASET", self.tr("dataset.yaml")))
        for name, _, label in COUNTS:
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))

    def run_stage(self, parameters, context, feedback):
        path, layer = self.parameterAsCompatibleSourceLayerPathAndLayerName(
            parameters, "POLYGONS", context, ["gpkg", "shp"], "gpkg", feedback)
        fields = self.parameterAsFields(parameters, "CLASS_FIELD", context)
        folder = self.parameterAsString(parameters, "OUTPUT_FOLDER", context)
        summary = export_training_tiles(
            raster_file(self, parameters, "INPUT", context), path, fields[0], folder,
            tile=self.parameterAsInt(parameters, "TILE", context),
            overlap=self.parameterAsInt(parameters, "OVERLAP", context),
            split=self.parameterAsDouble(parameters, "SPLIT", context),
            seed=self.parameterAsInt(parameters, "SEED", context),
            image_format=IMAGE_FORMATS[self.parameterAsEnum(parameters, "FORMAT", context)],
            layer=layer or None, progress=progress_for(feedback))
        feedback.pushInfo(f"{summary['tiles']} tiles ({summary['train']} train, "
                          f"{summary['val']} val), {summary['labels']} labelled polygons")
        out = {"OUTPUT_FOLDER": folder, "DATASET": summary["dataset"]}
        for name, key, _ in COUNTS:
            out[name] = summary[key]
        return out
