"""The `semreg` Processing provider: one algorithm per pipeline stage, the full run, and the
same chain as a Graphical Modeler model (processing/models/*.model3)."""
import glob
import os

from qgis.core import QgsProcessingModelAlgorithm, QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

from .alg_apply_transform import ApplyTransformAlgorithm
from .alg_assess_accuracy import AssessAccuracyAlgorithm
from .alg_estimate_transform import EstimateTransformAlgorithm
from .alg_export_training import ExportTrainingTilesAlgorithm
from .alg_filter_matches import FilterMatchesAlgorithm
from .alg_match_features import MatchFeaturesAlgorithm
from .alg_rasterize import RasterizePointCloudAlgorithm
from .alg_register import RegisterAlgorithm
from .alg_segment_markings import SegmentMarkingsAlgorithm
from .alg_synthetic_scene import SyntheticSceneAlgorithm

HERE = os.path.dirname(__file__)
ICON = os.path.join(os.path.dirname(HERE), "icon.svg")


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
                    MatchFeaturesAlgorithm(), FilterMatchesAlgorithm(),
                    EstimateTransformAlgorithm(), AssessAccuracyAlgorithm(),
                    ApplyTransformAlgorithm(), RegisterAlgorithm()):
            self.addAlgorithm(alg)
        for path in sorted(glob.glob(os.path.join(HERE, "models", "*.model3"))):
            model = QgsProcessingModelAlgorithm()
            if model.fromFile(path):
                self.addAlgorithm(model)
