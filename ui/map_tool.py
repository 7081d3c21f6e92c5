"""Map tool for control-point pairs: click source then destination, drag ends, right-click off.

Event handlers only unpack the event (snapped map point, button) and call plain methods —
`add_source_point`, `add_destination_point`, `move_end`, `delete`, `click` — which take
QgsPointXY in canvas coordinates, so tests drive the tool without synthetic mouse events.
Snapping follows the project's snapping settings (e.g. to the vertices of marking polygons).

Source ends (point cloud) are drawn as blue circles, destination ends (ortho) as magenta
circles (around the layer's own crosses), each pair joined by a thin line.
"""
from qgis.core import (Qgis, QgsCoordinateTransform, QgsGeometry, QgsPointLocator, QgsPointXY,
                       QgsProject, QgsWkbTypes)
from qgis.gui import QgsMapTool, QgsRubberBand, QgsSnapIndicator
from qgis.PyQt.QtCore import Qt, pyqtSignal
from qgis.PyQt.QtGui import QColor

Geometry = QgsWkbTypes.GeometryType
DRAG_START_PX = 4  # a press that moves less than this is a click, not a drag
PICK_SOURCE = ("Click the feature on the point-cloud intensity raster (source), or drag an "
               "end to move it; right click an end to delete its pair.")
PICK_DESTINATION = "Now click the same feature on the ortho (destination); Esc cancels."
NO_LAYER = "Choose or create a control-point layer first (the editor's Layer field)."


def _band(canvas, geometry, colour, icon=None, width=1):
    band = QgsRubberBand(canvas, geometry)
    band.setColor(QColor(colour))
    band.setWidth(width)
    if icon is not None:
        band.setIcon(icon)
        band.setIconSize(12)
    return band


class ControlPointMapTool(QgsMapTool):
    status = pyqtSignal(str)

    def __init__(self, canvas, model):
        super().__init__(canvas)
        self.model = model
        self.pending_source = None  # QgsPointXY in the layer's CRS, waiting for its partner
        self._press = None          # (pixel position, (gcp_id, which) or None)
        self._dragging = False
        icons = QgsRubberBand.IconType
        self.source_band = _band(canvas, Geometry.PointGeometry, "#1f77b4", icons.ICON_CIRCLE, 2)
        self.destination_band = _band(canvas, Geometry.PointGeometry, "#ff00ff",
                                      icons.ICON_CIRCLE, 2)
        self.link_band = _band(canvas, Geometry.LineGeometry, "#404040")
        self.pending_band = _band(canvas, Geometry.PointGeometry, "#ff7f0e", icons.ICON_BOX, 3)
        self.drag_band = _band(canvas, Geometry.LineGeometry, "#ff7f0e", width=2)
        self.snap_indicator = QgsSnapIndicator(canvas)
        self.setCursor(Qt.CursorShape.CrossCursor)
        model.changed.connect(self.redraw)
        canvas.destinationCrsChanged.connect(self.redraw)
        self.redraw()

    # ---- coordinates ---------------------------------------------------------------------

    def _transform(self):
        layer = self.model.layer
        return QgsCoordinateTransform(self.canvas().mapSettings().destinationCrs(),
                                      layer.crs() if layer is not None else
                                      self.canvas().mapSettings().destinationCrs(),
                                      QgsProject.instance())

    def to_layer(self, point):
        return QgsPointXY(self._transform().transform(QgsPointXY(point)))

    def to_canvas(self, point):
        return QgsPointXY(self._transform().transform(
            QgsPointXY(point), Qgis.TransformDirection.Reverse))

    # ---- plain methods -------------------------------------------------------------------

    def add_source_point(self, point):
        """First click of a pair: the feature on the intensity raster (canvas coordinates)."""
        self.pending_source = self.to_layer(point)
        self.pending_band.reset(Geometry.PointGeometry)
        self.pending_band.addPoint(QgsPointXY(point))
        self.status.emit(PICK_DESTINATION)

    def add_destination_point(self, point):
        """Second click: the same feature on the ortho; adds the pair and returns its id."""
        if self.pending_source is None:
            raise RuntimeError("click the source (intensity raster) end first")
        gcp_id = self.model.add_pair(self.pending_source, self.to_layer(point))
        self.cancel_pending()
        return gcp_id

    def move_end(self, gcp_id, which, point):
        """Move the 'source' or 'destination' end of a pair to `point` (canvas coordinates)."""
        self.model.move_end(gcp_id, which, self.to_layer(point))

    def delete(self, gcp_id):
        self.model.delete(gcp_id)

    def cancel_pending(self):
        self.pending_source = None
        self.pending_band.reset(Geometry.PointGeometry)
        self.status.emit(PICK_SOURCE)

    def nearest_end(self, point, tolerance=None):
        """(gcp_id, 'source'|'destination') of the end nearest `point` within `tolerance`
        map units (default: the canvas's search radius), or None."""
        tolerance = self.searchRadiusMU(self.canvas()) if tolerance is None else tolerance
        best, best_d = None, tolerance
        for p in self.model.points():
            for which, (x, y) in (("source", (p.src_x, p.src_y)),
                                  ("destination", (p.dst_x, p.dst_y))):
                d = self.to_canvas(QgsPointXY(x, y)).distance(QgsPointXY(point))
                if d <= best_d:
                    best, best_d = (p.gcp_id, which), d
        return best

    def click(self, point, button):
        """A click without drag: left adds an end of a new pair, right deletes the pair under
        the cursor (or cancels a pending source). Returns the new pair's id when one is made."""
        if button == Qt.MouseButton.RightButton:
            hit = self.nearest_end(point)
            if hit is not None:
                self.delete(hit[0])
            else:
                self.cancel_pending()
            return None
        if button != Qt.MouseButton.LeftButton:
            return None
        if self.model.layer is None:   # e.g. the layer was removed while picking
            self.cancel_pending()
            self.status.emit(NO_LAYER)
            return None
        if self.pending_source is None:
            self.add_source_point(point)
            return None
        return self.add_destination_point(point)

    # ---- drawing -------------------------------------------------------------------------

    def redraw(self):
        for band, geometry in ((self.source_band, Geometry.PointGeometry),
                               (self.destination_band, Geometry.PointGeometry),
                               (self.link_band, Geometry.LineGeometry)):
            band.reset(geometry)
        crs = self.canvas().mapSettings().destinationCrs()
        for p in self.model.points():
            src = self.to_canvas(QgsPointXY(p.src_x, p.src_y))
            dst = self.to_canvas(QgsPointXY(p.dst_x, p.dst_y))
            self.source_band.addPoint(src, False)
            self.destination_band.addPoint(dst, False)
            self.link_band.addGeometry(QgsGeometry.fromPolylineXY([src, dst]), crs, False)
        for band in (self.source_band, self.destination_band, self.link_band):
            band.updatePosition()
            band.setVisible(bool(self.model.points()))  # bands hide when reset empty

    def clear(self):
        """Remove every mark of the tool from the canvas."""
        self.cancel_pending()
        for band in (self.source_band, self.destination_band):
            band.reset(Geometry.PointGeometry)
        for band in (self.link_band, self.drag_band):
            band.reset(Geometry.LineGeometry)

    # ---- Qt events: unpack and delegate --------------------------------------------------

    def canvasPressEvent(self, event):  # noqa: N802 (QGIS API)
        hit = None
        if event.button() == Qt.MouseButton.LeftButton:
            hit = self.nearest_end(event.mapPoint())
        self._press, self._dragging = (event.pos(), hit), False

    def canvasMoveEvent(self, event):  # noqa: N802 (QGIS API)
        point = event.snapPoint()
        self.snap_indicator.setMatch(event.mapPointMatch())
        if self._press is None or self._press[1] is None:
            return
        moved = (event.pos() - self._press[0]).manhattanLength()
        self._dragging = self._dragging or moved >= DRAG_START_PX
        if self._dragging:
            gcp_id, which = self._press[1]
            p = self.model.point(gcp_id)
            fixed = (p.dst_x, p.dst_y) if which == "source" else (p.src_x, p.src_y)
            self.drag_band.reset(Geometry.LineGeometry)
            self.drag_band.addPoint(self.to_canvas(QgsPointXY(*fixed)))
            self.drag_band.addPoint(point)

    def canvasReleaseEvent(self, event):  # noqa: N802 (QGIS API)
        point = event.snapPoint()
        press, dragging = self._press, self._dragging
        self._press, self._dragging = None, False
        self.drag_band.reset(Geometry.LineGeometry)
        try:
            if dragging and press is not None and press[1] is not None:
                self.move_end(*press[1], point)
            else:
                self.click(point, event.button())
        except RuntimeError as exc:   # an edit the layer refused: say so, no traceback
            self.status.emit(str(exc))

    def keyPressEvent(self, event):  # noqa: N802 (QGIS API)
        if event.key() == Qt.Key.Key_Escape:
            self.cancel_pending()

    def activate(self):
        super().activate()
        self.status.emit(PICK_SOURCE)

    def deactivate(self):
        self.cancel_pending()
        self.snap_indicator.setMatch(QgsPointLocator.Match())
        self.drag_band.reset(Geometry.LineGeometry)
        super().deactivate()
