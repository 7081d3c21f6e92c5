"""Result layers arrive styled: class colours for markings, status colours for matches,
exaggerated arrows for residuals. Applied by a post-processor when Processing loads a layer."""
import collections

from qgis.core import (QgsArrowSymbolLayer, QgsCategorizedSymbolRenderer, QgsFeatureRequest,
                       QgsFillSymbol,
                       QgsGeometryGeneratorSymbolLayer, QgsLineSymbol, QgsMarkerSymbol,
                       QgsProcessingLayerPostProcessorInterface, QgsRendererCategory,
                       QgsSingleSymbolRenderer)
from qgis.PyQt.QtGui import QColor

from ..core.classes import CLASSES

MATCH_COLOURS = {"kept": "#2ca02c", "semantic": "#d62728", "ransac": "#ff7f0e",
                 "prior": "#9467bd", "poor_class": "#8c564b"}


def style_markings(layer):
    cats = []
    for c in CLASSES:
        sym = QgsFillSymbol.createSimple({"color": "{},{},{},180".format(*c.color),
                                          "outline_color": "{},{},{}".format(*c.color),
                                          "outline_width": "0.2"})
        cats.append(QgsRendererCategory(c.id, sym, c.label))
    layer.setRenderer(QgsCategorizedSymbolRenderer("class_id", cats))


def _match_values(layer):
    """The kept/reason values a match layer holds, in MATCH_COLOURS order then the rest."""
    names = layer.fields().names()
    request = QgsFeatureRequest().setFlags(QgsFeatureRequest.Flag.NoGeometry)
    request.setSubsetOfAttributes([n for n in ("status", "reason") if n in names],
                                  layer.fields())
    seen = set()
    for f in layer.getFeatures(request):
        rejected = "status" in names and f["status"] == "rejected"
        seen.add(str(f["reason"] or "?") if rejected and "reason" in names else "kept")
    return [v for v in MATCH_COLOURS if v in seen] + sorted(seen - set(MATCH_COLOURS))


def style_matches(layer):
    """Kept green; rejected coloured by reason; the legend lists only the values present
    (a kept layer shows no reasons, a rejected one no 'kept')."""
    cats = []
    for value in _match_values(layer):
        sym = QgsLineSymbol.createSimple({"color": MATCH_COLOURS.get(value, "#7f7f7f"),
                                          "width": "0.4"})
        cats.append(QgsRendererCategory(value, sym, value))
    expr = "CASE WHEN \"status\" = 'rejected' THEN \"reason\" ELSE 'kept' END"
    layer.setRenderer(QgsCategorizedSymbolRenderer(expr, cats))


def style_residuals(layer, exaggeration=100):
    """Residual vectors drawn `exaggeration` times longer, as arrows."""
    arrow = QgsLineSymbol()
    arrow.changeSymbolLayer(0, QgsArrowSymbolLayer.create(
        {"head_length": "2", "head_thickness": "1.5", "arrow_width": "0.4", "is_curved": "0"}))
    arrow.symbolLayer(0).subSymbol().setColor(QColor("#d62728"))
    scaled = QgsGeometryGeneratorSymbolLayer.create({
        "geometryModifier": (f"make_line(start_point($geometry), translate(start_point("
                             f"$geometry), {exaggeration} * \"dx\", {exaggeration} * \"dy\"))"),
        "SymbolType": "Line"})
    scaled.setSubSymbol(arrow)
    sym = QgsLineSymbol()
    sym.changeSymbolLayer(0, scaled)
    layer.setRenderer(QgsSingleSymbolRenderer(sym))


def style_control_points(layer):
    sym = QgsMarkerSymbol.createSimple({"name": "cross2", "color": "#ff00ff", "size": "4",
                                        "outline_color": "#ff00ff", "outline_width": "0.6"})
    layer.setRenderer(QgsSingleSymbolRenderer(sym))


class StylePostProcessor(QgsProcessingLayerPostProcessorInterface):
    """Applies one style function to a layer once Processing has loaded it."""

    # sip deletes unreferenced post-processors before they run; one is used once, when its
    # run completes, so the last few hundred are plenty to keep
    _alive = collections.deque(maxlen=256)

    def __init__(self, style):
        super().__init__()
        self.style = style

    def postProcessLayer(self, layer, context, feedback):  # noqa: N802 (QGIS API name)
        self.style(layer)
        layer.triggerRepaint()

    @classmethod
    def create(cls, style):
        proc = cls(style)
        cls._alive.append(proc)
        return proc


def load_styled(context, path, name, style=None):
    """Ask Processing to load `path` on completion, styled by `style`."""
    details = context.LayerDetails(name, context.project(), name)
    if style is not None:
        details.setPostProcessor(StylePostProcessor.create(style))
    context.addLayerToLoadOnCompletion(path, details)
