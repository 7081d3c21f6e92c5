"""The `semreg` Processing provider: one algorithm per pipeline stage, the full run, and the
same chain as a Graphical Modeler model (processing/models/*.model3).

Each algorithm module is imported here, one by one, so that a missing Python package costs
only the algorithms that need it: those are listed all the same and refuse to run, naming the
package and the installer (QGIS must load the plugin whatever is installed).
"""
import glob
import importlib
import os

from qgis.core import QgsProcessingModelAlgorithm, QgsProcessingProvider
from qgis.PyQt.QtCore import QCoreApplication
from qgis.PyQt.QtGui import QIcon

from ..installer.deps import INSTALLER_HINT, module_requirement, problems
from ..installer.literals import module_constants
from .base import MissingPackageAlgorithm, SemregAlgorithm

HERE = os.path.dirname(__file__)
ICON = os.path.join(os.path.dirname(HERE), "icons", "semreg.svg")
# (module in processing/, class): the algorithms in toolbox order
ALGORITHMS = [("alg_synthetic_scene", "SyntheticSceneAlgorithm"),
              ("alg_rasterize", "RasterizePointCloudAlgorithm"),
              ("alg_segment_markings", "SegmentMarkingsAlgorithm"),
              ("alg_export_training", "ExportTrainingTilesAlgorithm"),
              ("alg_match_features", "MatchFeaturesAlgorithm"),
              ("alg_filter_matches", "FilterMatchesAlgorithm"),
              ("alg_estimate_transform", "EstimateTransformAlgorithm"),
              ("alg_assess_accuracy", "AssessAccuracyAlgorithm"),
              ("alg_apply_transform", "ApplyTransformAlgorithm"),
              ("alg_register", "RegisterAlgorithm"),
              ("alg_register_corridor", "RegisterCorridorAlgorithm")]
MODEL_NAMES = {"registerchain": "Register, stage by stage (model)"}


def tr(text):
    return QCoreApplication.translate("SemregProvider", text)


def _class_constants(module, cls):
    """NAME, DISPLAY, GROUP of an algorithm class read from its source (it cannot be imported)."""
    values = {"GROUP": SemregAlgorithm.GROUP}
    values.update(module_constants(os.path.join("processing", module + ".py"),
                                   ("NAME", "DISPLAY", "GROUP"), cls))
    return values["NAME"], values["DISPLAY"], values["GROUP"]


def unavailable_reason(exc):
    """What a user reads when an algorithm's module failed to import: the package it needs,
    every package missing or unfit here (one missing import hides the next), the installer."""
    missing = getattr(exc, "name", None) if isinstance(exc, ModuleNotFoundError) else None
    req = module_requirement(missing) if missing else None
    what = (tr("needs the Python package {name}, which is not installed").format(name=req.name)
            if req is not None else
            tr("cannot load a Python package ({error})").format(error=f"{type(exc).__name__}: "
                                                                     f"{exc}"))
    unfit = ", ".join(s.requirement.name for s in problems())
    also = tr(" (missing or unfit here: {names})").format(names=unfit) if unfit else ""
    return tr("This algorithm {what}{also}. {hint}.").format(
        what=what, also=also, hint=INSTALLER_HINT[0].upper() + INSTALLER_HINT[1:])


def load_algorithm(module, cls):
    """(algorithm, None) or, when its module cannot be imported, (stand-in, reason)."""
    try:
        return getattr(importlib.import_module(f".{module}", __package__), cls)(), None
    except ImportError as exc:  # ModuleNotFoundError, or a package built for another numpy
        reason = unavailable_reason(exc)
        return MissingPackageAlgorithm(*_class_constants(module, cls), reason), reason


class ChainModel(QgsProcessingModelAlgorithm):
    """A shipped model under a readable name: in QGIS 3.22 a model's name is also its id."""

    def displayName(self):  # noqa: N802 (QGIS API name)
        name = MODEL_NAMES.get(self.name())
        return tr(name) if name else self.name()

    def createInstance(self):  # noqa: N802 (QGIS API name)
        copy = ChainModel()
        copy.loadVariant(self.toVariant())
        return copy


class SemregProvider(QgsProcessingProvider):
    ID = "semreg"

    def __init__(self):
        super().__init__()
        self.unavailable = {}   # algorithm name → why it cannot run

    def id(self):
        return self.ID

    def name(self):
        return tr("Semantic registration")

    def longName(self):  # noqa: N802 (QGIS API name)
        return tr("Semantic registration of MLS point clouds to UAV orthophotos")

    def icon(self):
        return QIcon(ICON)

    def loadAlgorithms(self):  # noqa: N802 (QGIS API name)
        self.unavailable = {}
        for module, cls in ALGORITHMS:
            alg, reason = load_algorithm(module, cls)
            if reason:
                self.unavailable[alg.name()] = reason
            self.addAlgorithm(alg)
        for path in sorted(glob.glob(os.path.join(HERE, "models", "*.model3"))):
            model = ChainModel()
            if model.fromFile(path):
                self.addAlgorithm(model)
