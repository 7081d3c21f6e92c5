"""semreg:applytransform — registered copies of point clouds, rasters and vector layers."""
import os

from qgis.core import (QgsProcessing, QgsProcessingOutputMultipleLayers,
                       QgsProcessingOutputString, QgsProcessingParameterFile,
                       QgsProcessingParameterFolderDestination,
                       QgsProcessingParameterMultipleLayers, QgsProcessingParameterString)

from ..core.apply import apply_to_files, pdal_matrix
from ..core.apply_corridor import apply_corridor_to_files
from ..core.atomic import write_json
from ..core.corridor.correction import is_corridor_json, read_corridor_json
from ..core.transform import read_transform_json
from .base import SemregAlgorithm, progress_for


class ApplyTransformAlgorithm(SemregAlgorithm):
    NAME = "applytransform"
    DISPLAY = "Apply transform"
    HELP = ("Stage 7. Writes registered copies of LAS/LAZ point clouds (streamed; every point "
            "attribute and VLR kept, header bounds and offsets updated), rasters (the affine "
            "goes into the geotransform: no resampling) and vector files. Inputs are never "
            "overwritten. Also writes the transform as a PDAL filters.transformation "
            "pipeline (pdal_transformation.json) for PDAL users. Given a corridor correction "
            "(from semreg:registercorridor), LAS/LAZ files are corrected point by point at "
            "each point's GPS time instead, with no step at segment joins.")

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        p = self.addHelpedParameter
        p(QgsProcessingParameterMultipleLayers("INPUTS", self.tr("Files to register"),
                                               QgsProcessing.SourceType.TypeFile),
          "LAS/LAZ files, rasters (GeoTIFF…) and vector files (GeoPackage…) in the point "
          "cloud's coordinates. A LAS/LAZ file in another CRS than the transform's is moved "
          "into that CRS with PROJ first, and its copy is written in it.")
        p(QgsProcessingParameterFile("TRANSFORM", self.tr("Transform JSON"), extension="json"),
          "Transform from semreg:estimatetransform (point cloud → reference), or a corridor "
          "correction (corridor.json) from semreg:registercorridor.")
        p(QgsProcessingParameterString("SUFFIX", self.tr("Name suffix"), "_registered"),
          "Added to each input's file name for its registered copy.")
        p(QgsProcessingParameterFolderDestination("OUTPUT_FOLDER", self.tr("Output folder")),
          "Folder for the registered copies and the PDAL pipeline.")
        self.addOutput(QgsProcessingOutputMultipleLayers("OUTPUT_FILES",
                                                         self.tr("Registered files")))
        self.addOutput(QgsProcessingOutputString("PDAL_MATRIX", self.tr("PDAL 4×4 matrix")))

    def run_stage(self, parameters, context, feedback):
        paths = self.parameterAsFileList(parameters, "INPUTS", context)
        source = self.parameterAsFile(parameters, "TRANSFORM", context)
        folder = self.parameterAsString(parameters, "OUTPUT_FOLDER", context)
        suffix = self.parameterAsString(parameters, "SUFFIX", context)
        if is_corridor_json(source):   # varies along the drive: no single PDAL matrix
            outputs = apply_corridor_to_files(paths, read_corridor_json(source), folder, suffix,
                                              progress_for(feedback))
            return {"OUTPUT_FILES": outputs, "PDAL_MATRIX": "", "OUTPUT_FOLDER": folder}
        transform, crs, _ = read_transform_json(source)
        outputs = apply_to_files(paths, transform, folder, suffix, progress_for(feedback), crs)
        matrix = pdal_matrix(transform)
        write_json(os.path.join(folder, "pdal_transformation.json"),
                   {"pipeline": [{"type": "filters.transformation", "matrix": matrix}],
                    "crs": crs})
        return {"OUTPUT_FILES": outputs, "PDAL_MATRIX": matrix, "OUTPUT_FOLDER": folder}
