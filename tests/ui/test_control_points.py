"""Control-point editor: map-tool methods edit the layer, residuals follow, files round-trip."""
import numpy as np
import pytest
from qgis.core import QgsPointXY, QgsProject, QgsSnappingConfig, QgsTolerance, QgsVectorLayer
from qgis.PyQt.QtCore import QEvent, QEventLoop, QPoint, Qt, QTimer
from qgis.gui import QgsMapMouseEvent

from semantic_registration.core.controlpoints import (read_gpkg, read_points_file,
                                                      write_points_file)
from semantic_registration.core.estimate import AUTO, fit_transform
from semantic_registration.core.matches import Matches, write_matches
from semantic_registration.core.raster_io import crs_wkt
from semantic_registration.core.transform import read_transform_json


def _fit(points):
    ctrl = [p for p in points if p.enabled and p.role == "control"]
    return fit_transform([[p.src_x, p.src_y] for p in ctrl],
                         [[p.dst_x, p.dst_y] for p in ctrl], AUTO).transform  # the default


def _expected(points, gcp_id, transform=None):
    t = transform or _fit(points)
    p = next(q for q in points if q.gcp_id == gcp_id)
    x, y = t.apply(p.src_x, p.src_y)
    return float(x - p.dst_x), float(y - p.dst_y)


def test_editor_reads_layer_and_fits(editor, test_scene):
    model = editor.model
    truth_points, _ = read_gpkg(test_scene["control_points"])
    assert model.rowCount() == len(truth_points) == 15
    assert model.ids()[:3] == ["GCP01", "GCP02", "GCP03"]
    assert model.residual("GCP03") == pytest.approx(_expected(truth_points, "GCP03"), abs=1e-9)
    assert 0 < model.accuracy["check"]["rmse_2d"] < 0.03  # picking noise of the scene
    assert "check RMSE" in editor.summary_label.text()


def test_add_move_delete_through_the_map_tool(editor, cp_layer):
    tool, model = editor.tool, editor.model
    src, dst = QgsPointXY(250012.0, 2650020.0), QgsPointXY(250012.6, 2650019.7)
    tool.add_source_point(src)
    assert tool.pending_source == src and cp_layer.featureCount() == 15
    gcp_id = tool.add_destination_point(dst)
    assert gcp_id == "GCP16" and cp_layer.featureCount() == 16
    added = model.point(gcp_id)
    assert (added.src_x, added.dst_y, added.origin) == (250012.0, 2650019.7, "manual")
    feature = next(f for f in cp_layer.getFeatures() if f["gcp_id"] == gcp_id)
    assert feature.geometry().asPoint() == dst
    # the new control point joined the fit: its residual is the refitted one
    assert model.residual(gcp_id) == pytest.approx(_expected(model.points(), gcp_id), abs=1e-9)
    before = model.residual(gcp_id)

    tool.move_end(gcp_id, "destination", QgsPointXY(250012.2, 2650019.9))
    moved = model.point(gcp_id)
    assert (moved.dst_x, moved.dst_y) == (250012.2, 2650019.9)
    feature = next(f for f in cp_layer.getFeatures() if f["gcp_id"] == gcp_id)
    assert feature.geometry().asPoint() == QgsPointXY(250012.2, 2650019.9)
    assert model.residual(gcp_id) != pytest.approx(before)
    tool.move_end(gcp_id, "source", QgsPointXY(250011.5, 2650020.5))
    assert model.point(gcp_id).src_x == 250011.5

    editor.undo()  # the source move
    editor.undo()  # the destination move
    assert (model.point(gcp_id).dst_x, model.point(gcp_id).src_x) == (250012.6, 250012.0)
    assert model.residual(gcp_id) == pytest.approx(before, abs=1e-12)

    tool.delete(gcp_id)
    assert cp_layer.featureCount() == 15 and gcp_id not in model.ids()
    editor.undo()
    assert gcp_id in model.ids()


def test_click_logic_and_rubber_bands(editor, cp_layer):
    tool, model = editor.tool, editor.model
    left, right = Qt.MouseButton.LeftButton, Qt.MouseButton.RightButton
    assert tool.click(QgsPointXY(250010.0, 2650010.0), left) is None
    gcp_id = tool.click(QgsPointXY(250010.5, 2650010.2), left)
    assert gcp_id in model.ids() and tool.pending_source is None
    assert tool.source_band.numberOfVertices() == 16
    first = model.points()[0]
    assert tool.nearest_end(QgsPointXY(first.src_x + 0.01, first.src_y), 0.05) == \
        (first.gcp_id, "source")
    tool.click(QgsPointXY(first.dst_x, first.dst_y), right)
    assert first.gcp_id not in model.ids() and cp_layer.featureCount() == 15


def test_drag_an_end_with_mouse_events(editor, qgis_canvas):
    tool, model = editor.tool, editor.model
    editor.set_picking(True)
    assert qgis_canvas.mapTool() is tool
    p = model.point("GCP05")
    to_px = qgis_canvas.getCoordinateTransform().transform
    start = to_px(p.dst_x, p.dst_y)
    end = to_px(p.dst_x + 0.5, p.dst_y - 0.25)
    for kind, where in ((QEvent.Type.MouseButtonPress, start), (QEvent.Type.MouseMove, end),
                        (QEvent.Type.MouseButtonRelease, end)):
        event = QgsMapMouseEvent(qgis_canvas, kind, QPoint(int(where.x()), int(where.y())),
                                 Qt.MouseButton.LeftButton, Qt.MouseButton.LeftButton)
        {QEvent.Type.MouseButtonPress: tool.canvasPressEvent,
         QEvent.Type.MouseMove: tool.canvasMoveEvent,
         QEvent.Type.MouseButtonRelease: tool.canvasReleaseEvent}[kind](event)
    moved = model.point("GCP05")
    pixel = qgis_canvas.mapUnitsPerPixel()
    assert moved.dst_x == pytest.approx(p.dst_x + 0.5, abs=pixel)
    assert moved.dst_y == pytest.approx(p.dst_y - 0.25, abs=pixel)
    assert (moved.src_x, moved.src_y) == (p.src_x, p.src_y)
    assert len(model.ids()) == 15


def test_table_edits_and_save(editor, cp_layer):
    model = editor.model
    column = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    row = model.ids().index("GCP01")
    enabled = model.index(row, column.index("On"))
    n_control = model.accuracy["control"]["n"]
    assert model.setData(enabled, Qt.CheckState.Unchecked, Qt.ItemDataRole.CheckStateRole)
    assert model.point("GCP01").enabled is False
    assert model.accuracy["control"]["n"] == n_control - 1
    role = model.index(row, column.index("Role"))
    assert not model.setData(role, "bogus")
    assert model.setData(role, "check")
    assert model.point("GCP01").role == "check"
    editor.save()
    saved, _ = read_gpkg(cp_layer.source().split("|")[0])
    first = next(p for p in saved if p.gcp_id == "GCP01")
    assert (first.enabled, first.role) == (False, "check")


def test_points_file_round_trip(editor, tmp_path, qgis_iface):
    model = editor.model
    path = tmp_path / "out.points"
    editor.export_points(str(path))
    points, crs = read_points_file(str(path))
    assert len(points) == 15 and "TWD97" in crs
    by_pos = {(round(p.dst_x, 6), round(p.dst_y, 6)): p for p in model.points()}
    for p in points:
        q = by_pos[(round(p.dst_x, 6), round(p.dst_y, 6))]
        assert (p.src_x, p.src_y) == pytest.approx((q.src_x, q.src_y), abs=1e-9)
    # the residual columns carry the live residuals
    line = path.read_text().splitlines()[2].split(",")
    first = model.points()[0]
    assert float(line[5]) == pytest.approx(model.residual(first.gcp_id)[0], abs=1e-9)

    # a file in another CRS is refused, not silently misplaced
    other = tmp_path / "other.points"
    write_points_file(str(other), points[:2], crs_wkt("EPSG:3857"))
    editor.import_points(str(other))
    assert "reproject" in editor.status.text() and len(model.ids()) == 15

    fresh = editor.new_layer(str(tmp_path / "fresh.gpkg"))
    assert editor.model.layer is fresh and editor.model.rowCount() == 0
    editor.import_points(str(path))
    assert fresh.featureCount() == 15 and editor.model.ids()[0] == "P1"
    coords = lambda pts: np.array(sorted((p.src_x, p.src_y, p.dst_x, p.dst_y) for p in pts))  # noqa
    np.testing.assert_allclose(coords(editor.model.points()), coords(points), rtol=0, atol=1e-9)


def test_residuals_against_the_run_transform(editor, test_scene):
    model = editor.model
    editor.transform_file.setFilePath(test_scene["truth"])
    truth = read_transform_json(test_scene["truth"])[0]
    assert model.residual("GCP02") == pytest.approx(
        _expected(model.points(), "GCP02", truth), abs=1e-9)
    assert "the run's transform" in editor.summary_label.text()
    editor.transform_file.setFilePath("")
    assert model.transform is None


def test_too_few_points_say_why(editor, tmp_path):
    editor.new_layer(str(tmp_path / "two.gpkg"))
    tool = editor.tool
    tool.add_source_point(QgsPointXY(250010.0, 2650010.0))
    tool.add_destination_point(QgsPointXY(250010.3, 2650010.1))
    assert editor.model.residual("GCP01") is None
    assert "at least 2" in editor.summary_label.text()
    tool.add_source_point(QgsPointXY(250015.0, 2650010.0))
    tool.add_destination_point(QgsPointXY(250015.3, 2650010.1))
    assert editor.model.residual("GCP01") == pytest.approx((0.0, 0.0), abs=1e-6)
    assert "auto: similarity fitted on 2" in editor.summary_label.text()


def test_promote_selected_matches(editor, tmp_path, cp_layer):
    src = np.array([[250005.0, 2650005.0], [250015.0, 2650030.0], [250025.0, 2650050.0]])
    path = tmp_path / "kept.gpkg"
    write_matches(str(path), Matches(src, src + 0.4, np.ones(3), np.ones(3, int),
                                     np.ones(3, int), ["t"] * 3), crs_wkt("EPSG:3826"))
    matches = QgsVectorLayer(str(path), "kept", "ogr")
    QgsProject.instance().addMapLayer(matches)
    editor.match_combo.setLayer(matches)
    assert editor.promote_selected() == 0  # nothing selected yet
    matches.selectByIds([f.id() for f in matches.getFeatures()][:2])
    assert editor.promote_selected() == 2
    auto = [p for p in editor.model.points() if p.origin == "auto"]
    assert len(auto) == 2 and {p.gcp_id for p in auto} == {"GCP16", "GCP17"}
    assert sorted(p.src_x for p in auto) == [250005.0, 250015.0]
    assert cp_layer.featureCount() == 17


def test_clicks_snap_to_marking_corners(editor, qgis_canvas, test_scene):
    markings = QgsVectorLayer(test_scene["markings"], "markings", "ogr")
    QgsProject.instance().addMapLayer(markings)
    qgis_canvas.setLayers([markings])
    config = QgsSnappingConfig(QgsProject.instance())
    config.setEnabled(True)
    config.setMode(QgsSnappingConfig.SnappingMode.AllLayers)
    config.setTypeFlag(QgsSnappingConfig.SnappingTypes.VertexFlag)
    config.setTolerance(12)
    config.setUnits(QgsTolerance.UnitType.Pixels)
    qgis_canvas.snappingUtils().setConfig(config)
    to_px = qgis_canvas.getCoordinateTransform().transform
    first = next(markings.getFeatures()).geometry().vertexAt(0)
    near = to_px(first.x() + 2 * qgis_canvas.mapUnitsPerPixel(), first.y())
    pos = QPoint(int(near.x()), int(near.y()))
    # the marking corner nearest to where the click lands
    clicked = qgis_canvas.getCoordinateTransform().toMapCoordinates(pos)
    corner = min((f.geometry().closestVertex(clicked)[0] for f in markings.getFeatures()),
                 key=lambda v: v.distance(clicked.x(), clicked.y()))
    assert corner.distance(clicked.x(), clicked.y()) > 0.05  # the click itself is off
    for _ in range(50):  # the canvas indexes layers for snapping in the background
        if qgis_canvas.snappingUtils().snapToMap(pos).isValid():
            break
        loop = QEventLoop()
        QTimer.singleShot(50, loop.quit)
        loop.exec()
    release = QgsMapMouseEvent(qgis_canvas, QEvent.Type.MouseButtonRelease, pos,
                               Qt.MouseButton.LeftButton, Qt.MouseButton.LeftButton)
    editor.tool.canvasReleaseEvent(release)
    assert editor.tool.pending_source.x() == pytest.approx(corner.x(), abs=1e-6)
    assert editor.tool.pending_source.y() == pytest.approx(corner.y(), abs=1e-6)
