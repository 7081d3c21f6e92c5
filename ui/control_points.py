"""Control-point editor: a table model over the control-point layer, with live residuals.

The layer (DESIGN.md schema, a GeoPackage opened as a QgsVectorLayer) is the one store: every
change goes through its edit buffer inside an edit command, so QGIS's undo/redo, the attribute
table and the map all see the same pairs, and saving is the layer's own save. Coordinates are
in the layer's CRS (the reference ortho's); the geometry sits at the destination end.

Residual = T(src) − dst in map units (as core.assess), for every pair, enabled or not, against
a given transform (the run's JSON) or else a fit on the enabled control points.
"""
import contextlib
import os
import re

import numpy as np
from qgis.core import (QgsCoordinateReferenceSystem, QgsFeature, QgsFeatureRequest,
                       QgsGeometry, QgsMapLayerProxyModel, QgsPointXY, QgsProject,
                       QgsVectorLayer, QgsWkbTypes)
from qgis.gui import QgsDockWidget, QgsFileWidget, QgsMapLayerComboBox
from qgis.PyQt.QtCore import QAbstractTableModel, QModelIndex, Qt, pyqtSignal
from qgis.PyQt.QtGui import QColor
from qgis.PyQt.QtWidgets import (QAbstractItemView, QComboBox, QFileDialog, QFormLayout,
                                 QGridLayout, QHBoxLayout, QHeaderView, QLabel, QPushButton,
                                 QStyledItemDelegate, QTableView, QVBoxLayout, QWidget)

from ..core.assess import assess
from ..core.controlpoints import (FIELDS, ROLES, ControlPoint, read_points_file, write_gpkg,
                                  write_points_file)
from ..core.errors import EstimationError, SemregError
from ..core.estimate import CHOICES, fit_transform
from ..core.transform import read_transform_json
from ..processing.styles import style_control_points
from .map_tool import ControlPointMapTool

Role = Qt.ItemDataRole
FIELD_NAMES = [name for name, _ in FIELDS]
COORDS = ("src_x", "src_y", "dst_x", "dst_y")
# column key → header; dx, dy and residual are computed, the rest are layer fields
COLUMNS = [("gcp_id", "ID"), ("src_x", "Source X"), ("src_y", "Source Y"),
           ("dst_x", "Dest. X"), ("dst_y", "Dest. Y"), ("enabled", "On"), ("role", "Role"),
           ("origin", "Origin"), ("dx", "dX (m)"), ("dy", "dY (m)"), ("residual", "Residual (m)")]
EDITABLE = {"gcp_id", "src_x", "src_y", "dst_x", "dst_y", "role"}
ENDS = {"source": ("src_x", "src_y"), "destination": ("dst_x", "dst_y")}


def is_control_point_layer(layer):
    """A point vector layer carrying the DESIGN.md control-point fields."""
    return (isinstance(layer, QgsVectorLayer) and layer.isValid()
            and layer.geometryType() == QgsWkbTypes.GeometryType.PointGeometry
            and all(name in layer.fields().names() for name in FIELD_NAMES))


def new_control_point_layer(path, crs, name="control points"):
    """Create an empty control-point GeoPackage in `crs` and open it, styled."""
    write_gpkg(path, [], crs.toWkt(crs.WktVariant.WKT1_GDAL) if crs.isValid() else "")
    layer = QgsVectorLayer(path, name, "ogr")
    style_control_points(layer)
    return layer


def compute_residuals(points, transform=None, model="affine"):
    """Residuals of every pair and the accuracy summary of the enabled ones.

    Returns (residuals {gcp_id: (dx, dy)}, summary per core.assess or None, note). Without a
    transform, one is fitted on the enabled control points; too few of them give no residuals
    and a note saying why.
    """
    if transform is None:
        control = [p for p in points if p.enabled and p.role == "control"]
        try:
            fit = fit_transform([[p.src_x, p.src_y] for p in control],
                                [[p.dst_x, p.dst_y] for p in control], model)
        except EstimationError as exc:
            return {}, None, str(exc)
        transform = fit.transform
        chosen = fit.model if fit.model == model else f"{model}: {fit.model}"
        note = f"{chosen} fitted on {len(control)} enabled control points"
    else:
        note = "the run's transform"
    if not points:
        return {}, None, note
    src = np.array([[p.src_x, p.src_y] for p in points])
    x, y = transform.apply(src[:, 0], src[:, 1])
    residuals = {p.gcp_id: (float(x[i] - p.dst_x), float(y[i] - p.dst_y))
                 for i, p in enumerate(points)}
    return residuals, assess(transform, points, model)[1], note


def next_id(existing, prefix="GCP"):
    """The first `prefix`NN id above every such id in use."""
    numbers = [int(i[len(prefix):]) for i in existing
               if i.startswith(prefix) and i[len(prefix):].isdigit()]
    return f"{prefix}{max(numbers, default=0) + 1:02d}"


def _natural(text):
    """Sort key that puts GCP9 before GCP10."""
    return [(0, int(part), "") if part.isdigit() else (1, 0, part)
            for part in re.split(r"(\d+)", text)]


def _number(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _point_of(feature):
    a = {name: feature[name] for name in FIELD_NAMES}
    return ControlPoint(str(a["gcp_id"] or ""), *(_number(a[k]) for k in COORDS),
                        bool(a["enabled"]) if a["enabled"] is not None else True,
                        str(a["role"] or "control"), str(a["origin"] or "manual"))


class ControlPointModel(QAbstractTableModel):
    """The pairs of a control-point layer as table rows, edited through the layer."""

    changed = pyqtSignal()  # after every refresh: pairs or residuals changed

    def __init__(self, layer=None, parent=None):
        super().__init__(parent)
        self.layer = None
        self._rows = []  # [(feature id, ControlPoint)]
        self.residuals, self.accuracy, self.note = {}, None, ""
        self.transform, self.fit_model = None, CHOICES[0]
        self.set_layer(layer)

    # ---- layer and transform -------------------------------------------------------------

    def set_layer(self, layer):
        """Edit `layer` (None to edit nothing); the layer must be a control-point layer."""
        if layer is not None and not is_control_point_layer(layer):
            raise ValueError(f"{layer.name()} is not a control-point layer: it needs the "
                             f"fields {', '.join(FIELD_NAMES)}")
        if self.layer is not None:
            for signal in self._signals(self.layer):
                signal.disconnect(self.refresh)
        self.layer = layer
        if layer is not None:
            for signal in self._signals(layer):
                signal.connect(self.refresh)
        self.refresh()

    @staticmethod
    def _signals(layer):
        # every edit command, undo and redo moves the undo stack's index
        return [layer.undoStack().indexChanged, layer.afterRollBack, layer.afterCommitChanges,
                layer.editingStarted]

    def set_transform(self, transform):
        """Residuals against this Affine; None: against a fit on the enabled control points."""
        self.transform = transform
        self.refresh()

    def set_transform_file(self, path):
        self.set_transform(read_transform_json(path)[0] if path else None)

    def set_fit_model(self, model):
        self.fit_model = model
        self.refresh()

    def refresh(self, *_):
        self.beginResetModel()
        self._rows = []
        if self.layer is not None:
            request = QgsFeatureRequest().setFlags(QgsFeatureRequest.Flag.NoGeometry)
            self._rows = sorted(((f.id(), _point_of(f)) for f in
                                 self.layer.getFeatures(request)),
                                key=lambda r: _natural(r[1].gcp_id))
        self.residuals, self.accuracy, self.note = compute_residuals(
            self.points(), self.transform, self.fit_model)
        self.endResetModel()
        self.changed.emit()

    # ---- reading -------------------------------------------------------------------------

    def points(self):
        return [p for _, p in self._rows]

    def point(self, gcp_id):
        return self._find(gcp_id)[1]

    def ids(self):
        return [p.gcp_id for _, p in self._rows]

    def residual(self, gcp_id):
        """(dx, dy) of a pair, or None when no transform could be had."""
        return self.residuals.get(gcp_id)

    def _find(self, gcp_id):
        for fid, p in self._rows:
            if p.gcp_id == gcp_id:
                return fid, p
        raise KeyError(f"no control point {gcp_id!r} in {self.layer.name()}")

    # ---- editing (each call is one undoable edit command) --------------------------------

    @contextlib.contextmanager
    def _edit(self, text):
        if self.layer is None:
            raise RuntimeError("choose or create a control-point layer first")
        if not self.layer.isEditable():
            self.layer.startEditing()
        self.layer.beginEditCommand(text)
        try:
            yield self.layer
        except Exception:
            self.layer.destroyEditCommand()
            raise
        self.layer.endEditCommand()

    def _feature(self, p):
        feature = QgsFeature(self.layer.fields())
        for name in FIELD_NAMES:
            feature[name] = getattr(p, name)
        feature.setGeometry(QgsGeometry.fromPointXY(QgsPointXY(p.dst_x, p.dst_y)))
        return feature

    def add_pair(self, source, destination, origin="manual", role="control"):
        """Add a pair from two QgsPointXY (layer CRS); returns its new id."""
        p = ControlPoint(next_id(self.ids()), source.x(), source.y(), destination.x(),
                         destination.y(), True, role, origin)
        self.add_points([p], f"Add control point {p.gcp_id}")
        return p.gcp_id

    def add_points(self, points, text="Add control points"):
        """Add ControlPoints in one edit command, renaming ids already in use."""
        used, added = set(self.ids()), []
        with self._edit(text) as layer:
            for p in points:
                if not p.gcp_id or p.gcp_id in used:
                    p = ControlPoint(next_id(used), *(getattr(p, n) for n in FIELD_NAMES[1:]))
                used.add(p.gcp_id)
                layer.addFeature(self._feature(p))
                added.append(p)
        return added

    def move_end(self, gcp_id, which, point):
        """Move the 'source' or 'destination' end of a pair to `point` (layer CRS)."""
        fid, _ = self._find(gcp_id)
        fx, fy = ENDS[which]
        with self._edit(f"Move {which} of {gcp_id}") as layer:
            self._set(layer, fid, fx, point.x())
            self._set(layer, fid, fy, point.y())
            if which == "destination":
                layer.changeGeometry(fid, QgsGeometry.fromPointXY(QgsPointXY(point)))

    def delete(self, gcp_id):
        self.delete_many([gcp_id])

    def delete_many(self, gcp_ids):
        fids = [self._find(i)[0] for i in gcp_ids]
        if fids:
            with self._edit(f"Delete {', '.join(gcp_ids)}") as layer:
                layer.deleteFeatures(fids)

    def set_value(self, gcp_id, name, value):
        """Change one field of a pair (coordinates move the geometry along)."""
        fid, p = self._find(gcp_id)
        if name == "gcp_id" and (not value or (value != gcp_id and value in self.ids())):
            raise ValueError(f"control-point id {value!r} is empty or already in use")
        if name == "role" and value not in ROLES:
            raise ValueError(f"role must be one of {', '.join(ROLES)}")
        with self._edit(f"Change {name} of {gcp_id}") as layer:
            self._set(layer, fid, name, value)
            if name in ("dst_x", "dst_y"):
                x = value if name == "dst_x" else p.dst_x
                y = value if name == "dst_y" else p.dst_y
                layer.changeGeometry(fid, QgsGeometry.fromPointXY(QgsPointXY(x, y)))

    @staticmethod
    def _set(layer, fid, name, value):
        layer.changeAttributeValue(fid, layer.fields().indexOf(name), value)

    # ---- files and matches ---------------------------------------------------------------

    def import_points_file(self, path):
        """Add the pairs of a QGIS Georeferencer `.points` file; returns how many.

        A file whose #CRS differs from the layer's is refused: its numbers would land in the
        wrong place."""
        points, wkt = read_points_file(path)
        crs = QgsCoordinateReferenceSystem.fromWkt(wkt) if wkt else None
        if crs is not None and self.layer is not None and crs != self.layer.crs():
            raise ValueError(f"{path} is in {crs.description() or 'another CRS'}, the layer "
                             f"in {self.layer.crs().description()}; reproject one of them")
        self.add_points(points, f"Import {len(points)} control points")
        return len(points)

    def export_points_file(self, path):
        """Write the pairs (with their current residuals) as a `.points` file."""
        crs = self.layer.crs() if self.layer is not None else None
        wkt = crs.toWkt(crs.WktVariant.WKT1_GDAL) if crs is not None and crs.isValid() else ""
        write_points_file(path, self.points(), wkt, self.residuals)

    def promote(self, features):
        """Turn match features (src_x, src_y, dst_x, dst_y fields) into pairs of origin 'auto'."""
        points = [ControlPoint("", float(f["src_x"]), float(f["src_y"]), float(f["dst_x"]),
                               float(f["dst_y"]), True, "control", "auto") for f in features]
        if points:
            self.add_points(points, f"Promote {len(points)} matches")
        return len(points)

    def save(self):
        """Commit the edit buffer to the file and keep editing."""
        if self.layer is not None and self.layer.isEditable():
            if not self.layer.commitChanges(False):
                raise RuntimeError("; ".join(self.layer.commitErrors()))

    # ---- QAbstractTableModel -------------------------------------------------------------

    def rowCount(self, parent=QModelIndex()):  # noqa: N802, B008 (Qt API)
        return 0 if parent.isValid() else len(self._rows)

    def columnCount(self, parent=QModelIndex()):  # noqa: N802, B008 (Qt API)
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section, orientation, role=Role.DisplayRole):  # noqa: N802 (Qt API)
        if orientation == Qt.Orientation.Horizontal and role == Role.DisplayRole:
            return COLUMNS[section][1]
        return None

    def _value(self, p, key):
        res = self.residuals.get(p.gcp_id)
        if key in ("dx", "dy"):
            return None if res is None else res[0 if key == "dx" else 1]
        if key == "residual":
            return None if res is None else float(np.hypot(*res))
        return getattr(p, key)

    def data(self, index, role=Role.DisplayRole):
        if not index.isValid():
            return None
        p = self._rows[index.row()][1]
        key = COLUMNS[index.column()][0]
        value = self._value(p, key)
        if key == "enabled":
            if role == Role.CheckStateRole:
                return Qt.CheckState.Checked if value else Qt.CheckState.Unchecked
            return None
        if role == Role.DisplayRole:
            if isinstance(value, float):
                return f"{value:+.3f}" if key in ("dx", "dy") else f"{value:.3f}"
            return "–" if value is None else str(value)
        if role == Role.EditRole:
            return value
        if role == Role.ToolTipRole and isinstance(value, float):
            return repr(value)
        if role == Role.ForegroundRole and not p.enabled:
            return QColor("#8c8c8c")
        if role == Role.TextAlignmentRole and isinstance(value, float):
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        return None

    def flags(self, index):
        flags = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        key = COLUMNS[index.column()][0]
        if key == "enabled":
            flags |= Qt.ItemFlag.ItemIsUserCheckable
        elif key in EDITABLE:
            flags |= Qt.ItemFlag.ItemIsEditable
        return flags

    def setData(self, index, value, role=Role.EditRole):  # noqa: N802 (Qt API)
        p = self._rows[index.row()][1]
        key = COLUMNS[index.column()][0]
        try:
            if key == "enabled" and role == Role.CheckStateRole:
                self.set_value(p.gcp_id, "enabled", value == Qt.CheckState.Checked
                               or value == int(Qt.CheckState.Checked))
            elif key in EDITABLE and role == Role.EditRole:
                self.set_value(p.gcp_id, key, float(value) if key in COORDS else str(value))
            else:
                return False
        except ValueError:
            return False
        return True


class ChoiceDelegate(QStyledItemDelegate):
    """A combo box editor for a column with a fixed set of values (the role)."""

    def __init__(self, choices, parent=None):
        super().__init__(parent)
        self.choices = list(choices)

    def createEditor(self, parent, option, index):  # noqa: N802 (Qt API)
        combo = QComboBox(parent)
        combo.addItems(self.choices)
        return combo

    def setEditorData(self, editor, index):  # noqa: N802 (Qt API)
        editor.setCurrentText(str(index.data(Role.EditRole)))

    def setModelData(self, editor, model, index):  # noqa: N802 (Qt API)
        model.setData(index, editor.currentText(), Role.EditRole)


class ControlPointEditor(QgsDockWidget):
    """Dock panel: pick the control-point layer, edit pairs on the map and in the table."""

    def __init__(self, canvas, iface=None, parent=None):
        super().__init__("Semantic Registration: control points", parent)
        self.setObjectName("SemanticRegistrationControlPoints")
        self.iface = iface
        self.canvas = canvas
        self.model = ControlPointModel(parent=self)
        self.tool = ControlPointMapTool(canvas, self.model)
        self._build()
        self.model.changed.connect(self._show_summary)
        self.tool.status.connect(self.status.setText)
        self.tool.deactivated.connect(lambda: self.pick_button.setChecked(False))
        self.layer_combo.layerChanged.connect(self.use_layer)
        self.use_layer(self.layer_combo.currentLayer())

    def _build(self):
        """Table (with summary and hints) on the left, the controls in a column beside it:
        laid out for the bottom of the window, like the Georeferencer's point table."""
        body = QWidget()
        columns = QHBoxLayout(body)
        left = QVBoxLayout()
        self.table = QTableView()
        self.table.setModel(self.model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setItemDelegateForColumn([k for k, _ in COLUMNS].index("role"),
                                            ChoiceDelegate(ROLES, self.table))
        self.table.verticalHeader().setVisible(False)
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        header.setStretchLastSection(True)
        self.table.setAlternatingRowColors(True)
        left.addWidget(self.table, 1)
        self.summary_label = QLabel()
        self.summary_label.setWordWrap(True)
        left.addWidget(self.summary_label)
        self.status = QLabel("Choose or create a control-point layer.")
        self.status.setWordWrap(True)
        left.addWidget(self.status)
        columns.addLayout(left, 3)
        right = QVBoxLayout()
        right.addLayout(self._form())
        right.addLayout(self._tool_grid())
        right.addStretch(1)
        columns.addLayout(right, 1)
        self.setWidget(body)

    def _form(self):
        form = QFormLayout()
        row = QHBoxLayout()
        self.layer_combo = QgsMapLayerComboBox()
        self.layer_combo.setFilters(QgsMapLayerProxyModel.Filter.PointLayer)
        self.layer_combo.setAllowEmptyLayer(True)
        row.addWidget(self.layer_combo, 1)
        row.addWidget(self._button("New…", self.new_layer, "Create an empty control-point "
                                                             "GeoPackage in the map's CRS."))
        form.addRow("Layer", row)
        self.transform_file = QgsFileWidget()
        self.transform_file.setFilter("Transform JSON (*.json)")
        self.transform_file.setToolTip("Residuals against this transform (the run's "
                                       "transform.json). Empty: a fit on the enabled control "
                                       "points.")
        self.transform_file.fileChanged.connect(self.use_transform_file)
        form.addRow("Residuals vs", self.transform_file)
        self.fit_model = QComboBox()
        self.fit_model.addItems(list(CHOICES))
        self.fit_model.currentTextChanged.connect(self.model.set_fit_model)
        form.addRow("Fit model", self.fit_model)
        self.match_combo = QgsMapLayerComboBox()
        self.match_combo.setFilters(QgsMapLayerProxyModel.Filter.LineLayer)
        self.match_combo.setAllowEmptyLayer(True)
        form.addRow("Matches", self.match_combo)
        return form

    def _button(self, text, slot, tip="", checkable=False):
        button = QPushButton(text)
        button.setToolTip(tip)
        button.setCheckable(checkable)
        (button.toggled if checkable else button.clicked).connect(slot)
        return button

    def _tool_grid(self):
        grid = QGridLayout()
        self.pick_button = self._button("Pick on map", self.set_picking,
                                        "Left click: the feature on the point-cloud intensity "
                                        "raster, then the same on the ortho. Drag an end to "
                                        "move it; right click an end to delete its pair.", True)
        buttons = [self.pick_button]
        for text, slot, tip in (("Delete", self.delete_selected, "Delete the selected pairs."),
                                ("Undo", self.undo, "Undo the last edit of the layer."),
                                ("Redo", self.redo, "Redo."),
                                ("Import…", self.import_points, "Add the pairs of a QGIS "
                                                                "Georeferencer .points file."),
                                ("Export…", self.export_points, "Write a .points file."),
                                ("Promote matches", self.promote_selected,
                                 "Add the selected features of the match layer as control "
                                 "points (origin auto)."),
                                ("Save", self.save, "Save the layer's edits to its file.")):
            buttons.append(self._button(text, slot, tip))
        for i, button in enumerate(buttons):
            grid.addWidget(button, i // 2, i % 2)
        return grid

    # ---- plain methods (slots and tests) -------------------------------------------------

    def use_layer(self, layer):
        """Edit `layer` if it is a control-point layer; returns whether it was taken."""
        if layer is not None and not is_control_point_layer(layer):
            self.status.setText(f"{layer.name()} lacks the control-point fields "
                                f"({', '.join(FIELD_NAMES)}); choose another or create one.")
            self.model.set_layer(None)
            return False
        self.model.set_layer(layer)
        if layer is not None:
            self.status.setText("Pick on map to add pairs; edit cells in the table.")
        return layer is not None

    def use_transform_file(self, path):
        """Residuals against the transform JSON at `path`; a path being typed (a folder, a
        file not there yet, not JSON) says so in the status line instead of raising."""
        path = path.strip()
        if path and not os.path.isfile(path):
            self.model.set_transform_file("")
            self.status.setText(f"{path} is no transform file yet; residuals are against a fit "
                                "on the enabled control points.")
            return
        try:
            self.model.set_transform_file(path)
        except (SemregError, OSError, ValueError, KeyError) as exc:
            self.model.set_transform_file("")
            self.status.setText(f"{path} cannot be used as a transform: {exc}")

    def new_layer(self, path=None):
        """Create, load and select a new control-point layer (asks for a path if none)."""
        if not path:
            path, _ = QFileDialog.getSaveFileName(self, "New control-point layer", "",
                                                  "GeoPackage (*.gpkg)")
            if not path:
                return None
        layer = new_control_point_layer(path, self.canvas.mapSettings().destinationCrs())
        QgsProject.instance().addMapLayer(layer)
        self.layer_combo.setLayer(layer)
        return layer

    def set_picking(self, on):
        if on:
            self.canvas.setMapTool(self.tool)
        elif self.canvas.mapTool() is self.tool:
            self.canvas.unsetMapTool(self.tool)

    def selected_ids(self):
        rows = sorted({i.row() for i in self.table.selectionModel().selectedRows()})
        ids = self.model.ids()
        return [ids[r] for r in rows]

    def delete_selected(self):
        self.model.delete_many(self.selected_ids())

    def undo(self):
        if self.model.layer is not None:
            self.model.layer.undoStack().undo()

    def redo(self):
        if self.model.layer is not None:
            self.model.layer.undoStack().redo()

    def save(self):
        try:
            self.model.save()
            self.status.setText("Saved.")
        except RuntimeError as exc:
            self.status.setText(f"Saving failed: {exc}")

    def import_points(self, path=None):
        path = path or QFileDialog.getOpenFileName(self, "Import control points", "",
                                                   "QGIS GCP files (*.points)")[0]
        if path:
            try:
                n = self.model.import_points_file(path)
                self.status.setText(f"Imported {n} pairs from {path}.")
            except (SemregError, RuntimeError, ValueError) as exc:
                self.status.setText(str(exc))

    def export_points(self, path=None):
        path = path or QFileDialog.getSaveFileName(self, "Export control points", "",
                                                   "QGIS GCP files (*.points)")[0]
        if path:
            self.model.export_points_file(path)
            self.status.setText(f"Wrote {len(self.model.points())} pairs to {path}.")

    def promote_selected(self):
        """Promote the selected features of the chosen match layer."""
        layer = self.match_combo.currentLayer()
        features = layer.selectedFeatures() if layer is not None else []
        if not features:
            self.status.setText("Select matches on the map (in the match layer chosen above) "
                                "first.")
            return 0
        n = self.model.promote(features)
        self.status.setText(f"Promoted {n} matches to control points.")
        return n

    def _show_summary(self):
        acc, note = self.model.accuracy, self.model.note
        if acc is None:
            self.summary_label.setText(f"No residuals: {note}" if note else "")
            return
        parts = []
        for group in ("control", "check"):
            g = acc[group]
            if g["n"]:
                parts.append(f"{group} RMSE {100 * g['rmse_2d']:.1f} cm (n={g['n']})")
        text = "; ".join(parts) or "no enabled pairs"
        self.summary_label.setText(f"{text} — residuals vs {note}.")

    def unload(self):
        """Leave the canvas as it was: the tool off, its marks gone."""
        self.set_picking(False)
        self.tool.clear()
