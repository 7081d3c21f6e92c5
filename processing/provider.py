"""The `semreg` Processing provider: one algorithm per pipeline stage."""
import os

from qgis.core import QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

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
        for alg in (SyntheticSceneAlgorithm(),):
            self.addAlgorithm(alg)
