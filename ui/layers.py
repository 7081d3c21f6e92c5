"""Result layers of a run, kept together in one layer-tree group and styled on arrival."""
import os
from dataclasses import dataclass

from qgis.core import (QgsContrastEnhancement, QgsLineSymbol, QgsPalettedRasterRenderer,
                       QgsProject, QgsRasterLayer, QgsRasterMinMaxOrigin, QgsRasterRange,
                       QgsSingleBandGrayRenderer, QgsSingleSymbolRenderer, QgsVectorLayer)
from qgis.PyQt.QtGui import QColor

from ..core.classes import CLASSES

GROUP_PREFIX = "Registration: "


@dataclass(frozen=True)
class LayerSpec:
    """A file a step writes and how it appears in QGIS."""
    path: str
    name: str
    kind: str             # "raster" or "vector"
    style: object = None  # function(layer) applied once loaded
    visible: bool = True


def style_intensity(layer):
    """Band 1 (intensity) in grey, stretched over 2–98 %: band 2 holds point counts."""
    layer.setRenderer(QgsSingleBandGrayRenderer(layer.dataProvider(), 1))
    stretch = QgsContrastEnhancement.ContrastEnhancementAlgorithm.StretchToMinimumMaximum
    layer.setContrastEnhancement(stretch, QgsRasterMinMaxOrigin.Limits.CumulativeCut)


def style_semantic(layer):
    """Class rasters in the class colours; the legend lists the 13 classes, not the 256 entries
    of the file's colour table; background (0) is not drawn."""
    layer.dataProvider().setUserNoDataValue(1, [QgsRasterRange(0, 0)])
    classes = [QgsPalettedRasterRenderer.Class(c.id, QColor(*c.color), c.label) for c in CLASSES]
    layer.setRenderer(QgsPalettedRasterRenderer(layer.dataProvider(), 1, classes))


def style_shift(layer):
    """A corridor's shift field: band 1 (dx) in grey over its range; no data beyond the
    drive's reach stays transparent."""
    layer.setRenderer(QgsSingleBandGrayRenderer(layer.dataProvider(), 1))
    stretch = QgsContrastEnhancement.ContrastEnhancementAlgorithm.StretchToMinimumMaximum
    layer.setContrastEnhancement(stretch, QgsRasterMinMaxOrigin.Limits.MinMax)


def style_candidates(layer):
    """Unfiltered matches: thin grey lines, so the filter stage's colours stand out later."""
    layer.setRenderer(QgsSingleSymbolRenderer(
        QgsLineSymbol.createSimple({"color": "#7f7f7f", "width": "0.2"})))


def run_group(folder, project=None):
    """The layer-tree group of the run writing into `folder` (created on first use)."""
    root = (project or QgsProject.instance()).layerTreeRoot()
    title = GROUP_PREFIX + os.path.basename(os.path.normpath(folder))
    return root.findGroup(title) or root.insertGroup(0, title)


def layer_path(layer):
    """The file behind a layer (without the '|layername=' part); '' for no layer."""
    return layer.source().split("|")[0] if layer is not None else ""


def remove_layers_of(paths, project=None):
    """Take layers reading any of `paths` out of the project (before a step rewrites them)."""
    project = project or QgsProject.instance()
    wanted = {os.path.normpath(p) for p in paths}
    stale = [lid for lid, lyr in project.mapLayers().items()
             if os.path.normpath(layer_path(lyr)) in wanted]
    if stale:
        project.removeMapLayers(stale)


def add_to_group(group, spec, project=None):
    """Load `spec` into `group`, replacing an older layer of the same file; None if unreadable.

    Vectors go on top of the group and rasters below, so matches draw over markings and
    markings over the rasters.
    """
    if not os.path.exists(spec.path):
        return None
    project = project or QgsProject.instance()
    remove_layers_of([spec.path], project)
    if spec.kind == "raster":
        layer = QgsRasterLayer(spec.path, spec.name)
    else:
        layer = QgsVectorLayer(spec.path, spec.name, "ogr")
    if not layer.isValid():
        return None
    if spec.style is not None:
        spec.style(layer)
    project.addMapLayer(layer, False)
    node = group.addLayer(layer) if spec.kind == "raster" else group.insertLayer(0, layer)
    node.setItemVisibilityChecked(spec.visible)
    return layer


def group_layers(group):
    """{layer name: layer} of a group, for the summary and tests."""
    return {node.layer().name(): node.layer() for node in group.findLayers() if node.layer()}
