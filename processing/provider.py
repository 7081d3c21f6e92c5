"""The `semreg` Processing provider: one algorithm per pipeline stage."""
import os

from qgis.core import QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

from .alg_apply_transform import ApplyTransformAlgorithm
from .alg_assess_accuracy import AssessAccuracyAlgorithm
from .alg_estimate_transform import EstimateTransformAlgorithm
from .alg_export_training import ExportTrainingTilesAlgorithm
from .alg_filter_matches import FilterMatchesAlgorithm
from .alg_rasterize import RasterizePointCloudAlgorithm
from .alg_segment_markings import SegmentMarkingsAlgorithm
from .alg_synthetic_scene import SyntheticSceneAlgorithm

ICON = os.path.join(os.path.dirname(os.path.dirname(__file__)), "icon.svg")


class SemregProvider(QgsProcessingProvider):
    ID = "semreg"

    def id(self):
        return self.ID

    def name(self):
        return "Semantic registration"

    def longName(self):  # noqa: N802 (QGIS API name)
        return "Semantic registration of MLS point clouds to UAV orthophotos"

    def icon(self):
        return QIcon(ICON)

    def loadAlgorithms(self):  # noqa: N802 (QGIS API name)
        for alg in (SyntheticSceneAlgorithm(), RasterizePointCloudAlgorithm(),
                    SegmentMarkingsAlgorithm(), ExportTrainingTilesAlgorithm(),
                    FilterMatchesAlgorithm(), EstimateTransformAlgorithm(),
                    AssessAccuracyAlgorithm(), ApplyTransformAlgorithm()):
            self.addAlgorithm(alg)
