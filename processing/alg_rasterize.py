"""semreg:rasterizepointcloud — ground intensity raster of one or many LAS/LAZ files."""
from qgis.core import (QgsProcessing, QgsProcessingOutputNumber,
                       QgsProcessingParameterCrs, QgsProcessingParameterEnum,
                       QgsProcessingParameterExtent, QgsProcessingParameterMultipleLayers,
                       QgsProcessingParameterNumber, QgsProcessingParameterRasterDestination,
                       QgsProcessingParameterRasterLayer)

from ..core.rasterize.ground import CsfParams
from ..core.rasterize.stage import rasterize_pointcloud
from .base import SemregAlgorithm, progress_for
from .qgis_io import crs_strings, optional_raster_file

Number = QgsProcessingParameterNumber.Type
GROUND = ["csf", "classification", "none"]
STATISTICS = ["mean", "max", "median"]
NORMALIZE = ["none", "uint8", "uint16"]
COUNTS = [("POINTS_READ", "points_read", "Points read"),
          ("GROUND_POINTS", "ground_points", "Ground points"),
          ("CELLS_WITH_DATA", "cells_with_data", "Cells with points"),
          ("CELLS_FILLED", "filled_cells", "Cells filled by TIN")]


class RasterizePointCloudAlgorithm(SemregAlgorithm):
    NAME = "rasterizepointcloud"
    DISPLAY = "Rasterize point cloud intensity"
    HELP = ("Stage 1. Turns one or many LAS/LAZ files (a drive split into tiles) into a ground "
            "intensity GeoTIFF: ground points are selected (cloth simulation filter, the "
            "file's class 2, or all points), their intensity is gridded (mean, max or median "
            "per cell), narrow holes are filled by linear (TIN) interpolation, and a maximum "
            "filter makes markings crisp. Band 2 holds the ground points per cell. Given a "
            "reference raster (the ortho), the grid takes its cell size and is snapped to its "
            "pixels over the overlap (the points moved into its CRS when theirs differs). "
            "Points stream in chunks and the raster is written by tile, so long drives fit in "
            "bounded memory.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        d = CsfParams()
        p = self.addHelpedParameter
        p(QgsProcessingParameterMultipleLayers("POINTCLOUDS", self.tr("Point clouds (LAS/LAZ)"),
                                               QgsProcessing.SourceType.TypeFile),
          "One or more LAS/LAZ files of the drive; any LAS version and point format.")
        p(QgsProcessingParameterRasterLayer("REFERENCE", self.tr("Reference raster (ortho)"),
                                            optional=True),
          "The output grid snaps to this raster's pixels and takes its cell size (unless a "
          "cell size is given). Must overlap the point clouds. In another CRS than theirs "
          "(a national grid against the drone's UTM), the points are moved into its CRS "
          "with PROJ as they are read, and the output is in its CRS, as semreg:register "
          "does.")
        p(QgsProcessingParameterNumber("CELL_SIZE", self.tr("Cell size (m)"), Number.Double,
                                       optional=True, minValue=0.001),
          "Output cell size in map units. Default: the reference raster's pixel size.")
        p(QgsProcessingParameterExtent("EXTENT", self.tr("Extent"), optional=True),
          "Output extent when no reference is given. Default: the point clouds' bounds.")
        p(QgsProcessingParameterCrs("CRS", self.tr("Override CRS"), optional=True),
          "CRS of the point clouds when their files carry none (or carry a wrong one).")
        p(QgsProcessingParameterEnum("GROUND", self.tr("Ground selection"), GROUND,
                                     defaultValue=0),
          "csf: cloth simulation filter (the paper's; works on unclassified drives); "
          "classification: the files' ASPRS class 2; none: every point.")
        p(QgsProcessingParameterNumber("CSF_RESOLUTION", self.tr("CSF cloth resolution (m)"),
                                       Number.Double, d.cloth_resolution, minValue=0.05),
          "Distance between the cloth's nodes.", advanced=True)
        p(QgsProcessingParameterNumber("CSF_RIGIDNESS", self.tr("CSF rigidness"), Number.Integer,
                                       d.rigidness, minValue=1, maxValue=3),
          "1 for steep terrain … 3 for flat roads.", advanced=True)
        p(QgsProcessingParameterNumber("CSF_THRESHOLD", self.tr("CSF ground threshold (m)"),
                                       Number.Double, d.class_threshold, minValue=0.01),
          "Points this close to the cloth count as ground (kerbs are about 0.15 m).",
          advanced=True)
        p(QgsProcessingParameterEnum("STATISTIC", self.tr("Cell value"), STATISTICS,
                                     defaultValue=0),
          "Intensity of a cell from its ground points: mean, max or median.")
        p(QgsProcessingParameterNumber("MAX_GAP", self.tr("Largest gap filled (cells)"),
                                       Number.Double, 5, minValue=0),
          "Holes up to this width are filled by TIN interpolation; wider ones stay nodata.")
        p(QgsProcessingParameterEnum("NORMALIZE", self.tr("Normalise"), NORMALIZE,
                                     defaultValue=0),
          "none keeps intensity as float; uint8/uint16 stretch 2–98 % to that type.")
        p(QgsProcessingParameterNumber("MAX_FILTER", self.tr("Maximum filter (px)"),
                                       Number.Integer, 3, minValue=0, maxValue=15),
          "Size of the maximum filter that makes markings crisp (odd; 0 or 1 for none).")
        p(QgsProcessingParameterRasterDestination("OUTPUT", self.tr("Intensity raster")),
          "GeoTIFF: band 1 intensity, band 2 ground points per cell.")
        for name, _, label in COUNTS:
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))

    def run_stage(self, parameters, context, feedback):
        reference = optional_raster_file(self, parameters, "REFERENCE", context)
        crs = self.parameterAsCrs(parameters, "CRS", context)
        extent = None
        if parameters.get("EXTENT"):
            r = self.parameterAsExtent(parameters, "EXTENT", context)
            extent = (r.xMinimum(), r.yMinimum(), r.xMaximum(), r.yMaximum())
        cell = (self.parameterAsDouble(parameters, "CELL_SIZE", context)
                if parameters.get("CELL_SIZE") not in (None, "") else None)
        output = self.parameterAsOutputLayer(parameters, "OUTPUT", context)
        summary = rasterize_pointcloud(
            self.parameterAsFileList(parameters, "POINTCLOUDS", context), output,
            reference=reference, cell_size=cell, extent=extent,
            crs=crs_strings(crs)[1] if crs.isValid() else None,
            ground=GROUND[self.parameterAsEnum(parameters, "GROUND", context)],
            csf_params={
                "cloth_resolution": self.parameterAsDouble(parameters, "CSF_RESOLUTION",
                                                           context),
                "rigidness": self.parameterAsInt(parameters, "CSF_RIGIDNESS", context),
                "class_threshold": self.parameterAsDouble(parameters, "CSF_THRESHOLD",
                                                          context)},
            statistic=STATISTICS[self.parameterAsEnum(parameters, "STATISTIC", context)],
            max_gap=self.parameterAsDouble(parameters, "MAX_GAP", context),
            normalize=NORMALIZE[self.parameterAsEnum(parameters, "NORMALIZE", context)],
            max_filter=self.parameterAsInt(parameters, "MAX_FILTER", context),
            reproject=True, progress=progress_for(feedback))
        feedback.pushInfo(f"{summary.get('ground_points')} ground points of "
                          f"{summary.get('points_read')} on a {summary['grid']} grid")
        out = {"OUTPUT": output}
        for name, key, _ in COUNTS:
            out[name] = summary.get(key)
        return out
