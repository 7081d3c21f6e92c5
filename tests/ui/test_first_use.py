"""The rough edges of first use, each shown on the real widgets (offscreen QGIS)."""
import os

import pytest
from qgis.core import QgsApplication, QgsProject
from qgis.PyQt.QtCore import QPoint, QPointF, Qt
from qgis.PyQt.QtGui import QColor, QWheelEvent
from qgis.PyQt.QtWidgets import QPushButton

from semantic_registration import classFactory
from semantic_registration.core.transform import Affine, write_transform_json
from semantic_registration.processing.base import MissingPackageAlgorithm
from semantic_registration.ui import stages
from semantic_registration.ui.summary import VERDICT_COLOURS


def _wheel(widget, steps=3):
    """A real wheel event (three notches up) delivered to `widget`."""
    event = QWheelEvent(QPointF(5, 5), QPointF(widget.mapToGlobal(QPoint(5, 5))), QPoint(0, 0),
                        QPoint(0, 120 * steps), Qt.MouseButton.NoButton,
                        Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
    QgsApplication.sendEvent(widget, event)


def test_wheel_over_an_unfocused_spin_box_leaves_it_alone(dock):
    dock.show()
    dock.max_offset.clearFocus()
    _wheel(dock.max_offset)
    assert dock.max_offset.value() == 3.0
    before = dock.ground.currentIndex()
    _wheel(dock.ground)
    assert dock.ground.currentIndex() == before
    # once clicked into, the wheel changes it as usual
    dock.max_offset.setFocus(Qt.FocusReason.MouseFocusReason)
    QgsApplication.processEvents()
    if dock.max_offset.hasFocus():   # offscreen windows may not take focus
        _wheel(dock.max_offset)
        assert dock.max_offset.value() > 3.0
    dock.hide()


def test_dock_is_wide_enough_for_its_buttons(dock):
    dock.resize(dock.minimumSizeHint().width(), 900)
    dock.show()
    QgsApplication.processEvents()
    body = dock.scroll_area.widget()
    assert dock.scroll_area.minimumWidth() > body.minimumSizeHint().width()
    assert body.width() >= body.minimumSizeHint().width()
    for button in body.findChildren(QPushButton):
        if button.isVisibleTo(dock):
            assert button.width() >= button.minimumSizeHint().width(), button.text()
    assert dock.scroll_area.horizontalScrollBar().maximum() == 0   # nothing cut off
    dock.hide()


def test_options_show_readable_labels_and_keep_their_keys(dock, semreg_provider):
    assert dock.ground.currentText() == "Cloth simulation filter (csf)"
    assert dock.parameters()["ground"] == "csf"
    assert dock.transform_model.currentData() == "auto"
    alg = semreg_provider.algorithm("register")
    options = alg.parameterDefinition("METHOD").options()
    assert options[0] == "XFeat + LighterGlue (fast) (xfeat_lighterglue)"
    assert stages.enum_index("semreg:register", "METHOD", "sift_flann") == 2


def test_help_keeps_placeholders_in_angle_brackets(semreg_provider):
    alg = semreg_provider.algorithm("register")
    text = alg.parameterDefinition("WRITE_REGISTERED").help()
    assert "‹folder›/registered" in text and "<folder>" not in text


def test_the_modeler_model_has_a_readable_name(semreg_provider):
    model = semreg_provider.algorithm("registerchain")
    assert model.displayName() == "Register, stage by stage (model)"
    assert model.id() == "semreg:registerchain"   # scripts and models keep the id
    assert model.createInstance().displayName() == "Register, stage by stage (model)"


def test_a_file_that_is_no_las_gets_a_plain_message(dock, tmp_path):
    text_file = tmp_path / "notes.laz"
    text_file.write_text("not a point cloud")
    dock.pc_files.setFilePath(str(text_file))
    problems = stages.missing_inputs("rasterize", dock.parameters())
    assert len(problems) == 1
    assert "notes.laz is not a LAS/LAZ point cloud" in problems[0]
    assert "b'" not in problems[0] and "export it again" not in problems[0]
    assert not dock.run_stage("rasterize")


def _transform_folder(folder, verification=None):
    os.makedirs(folder, exist_ok=True)
    extra = {"verification": verification} if verification is not None else {}
    write_transform_json(os.path.join(folder, "transform.json"),
                         Affine(1.0, 0.0, 0.0, 1.0, 0.25, -0.5), "EPSG:3826", **extra)
    return folder


@pytest.mark.parametrize("verdict", ["ok", "doubtful", "failed"])
def test_summary_shows_the_verdict_in_its_colour(dock, tmp_path, verdict):
    reasons = ["markings agree over 92 % of their area", "another hypothesis 1 stripe off"]
    folder = _transform_folder(str(tmp_path / "verified"), {"verdict": verdict,
                                                            "reasons": reasons})
    dock.output_folder.setFilePath(folder)
    html = dock.summary_label.text()
    assert f"<b style='color:{VERDICT_COLOURS[verdict]}'>{verdict}</b>" in html
    for reason in reasons:
        assert reason in html
    assert QColor(VERDICT_COLOURS[verdict]).isValid()


def test_summary_without_verification_says_nothing_of_it(dock, tmp_path):
    dock.output_folder.setFilePath(_transform_folder(str(tmp_path / "plain")))
    html = dock.summary_label.text()
    assert "Correction" in html and "Verification" not in html


def test_a_stage_run_again_marks_the_later_ones_outdated(dock, tmp_path):
    folder = str(tmp_path / "chain")
    f = stages.files(folder)
    os.makedirs(folder)
    for i, key in enumerate(stages.STAGES):   # each stage's files a second after the last
        for name in stages.WRITES[key]:
            with open(f[name], "w") as fh:
                fh.write("{}")
            os.utime(f[name], (1_000_000 + i, 1_000_000 + i))
    assert all(stages.current(k, folder) for k in stages.STAGES)
    os.utime(f["kept"], (1_000_100, 1_000_100))      # the filter stage ran again
    os.utime(f["rejected"], (1_000_100, 1_000_100))
    assert [k for k in stages.STAGES if stages.current(k, folder)] == \
        ["rasterize", "segment", "match", "filter"]
    assert {"transform", "residuals", "report", "report_json"} <= stages.stale_files(folder)
    dock.output_folder.setFilePath(folder)
    texts = {k: b.text() for k, b in dock._stage_buttons.items()}
    assert texts["filter"].startswith("✓") and not texts["estimate"].startswith("✓")
    assert "outdated" in dock._stage_buttons["assess"].toolTip()
    assert "Correction" not in dock.summary_label.text()   # the old figures are not shown


def test_open_report_without_a_browser_says_where_it_is(dock, tmp_path):
    folder = str(tmp_path / "reported")
    os.makedirs(folder)
    report = stages.files(folder)["report"]
    with open(report, "w") as fh:
        fh.write("<html></html>")
    dock.output_folder.setFilePath(folder)
    logged = []
    QgsApplication.messageLog().messageReceived.connect(
        lambda text, tag, level: logged.append(text))
    opened = dock.open_report()
    QgsApplication.processEvents()
    if not opened:   # no browser offscreen: the user is told where the report is
        assert any(report in text and "no web browser" in text for text in logged), logged


def test_the_package_box_shows_only_when_packages_lack(dock):
    assert dock.refresh_packages() == []   # this venv has them all
    assert not dock.packages_box.isVisibleTo(dock)


def test_stand_in_algorithm_refuses_with_its_reason(dock):
    alg = MissingPackageAlgorithm("register", "Register", "Pipeline", "needs laspy; install it")
    assert alg.canExecute() == (False, "needs laspy; install it")
    assert alg.createInstance().name() == "register"
    assert alg.checkParameterValues({}, None)[0] is False


def test_editor_takes_a_typed_path_without_traceback(editor, tmp_path):
    for partial in (str(tmp_path), str(tmp_path / "tr"), str(tmp_path / "transform.jso")):
        editor.transform_file.setFilePath(partial)   # each keystroke's path
    assert "no transform file yet" in editor.status.text()
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    editor.transform_file.setFilePath(str(broken))
    assert "cannot be used as a transform" in editor.status.text()
    assert editor.model.transform is None


def test_picking_after_the_layer_is_removed_says_so(editor, cp_layer, qgis_canvas):
    editor.set_picking(True)
    centre = qgis_canvas.extent().center()
    editor.tool.click(centre, Qt.MouseButton.LeftButton)
    QgsProject.instance().removeMapLayer(cp_layer.id())
    QgsApplication.processEvents()
    assert editor.tool.click(centre, Qt.MouseButton.LeftButton) is None
    assert "control-point layer first" in editor.status.text()
    assert editor.tool.pending_source is None


def test_editor_opened_after_a_run_uses_its_transform(qgis_iface, semreg_provider, tmp_path,
                                                      monkeypatch):
    monkeypatch.setattr(qgis_iface, "removeDockWidget", lambda w: None, raising=False)
    monkeypatch.setattr(qgis_iface, "removePluginMenu", lambda m, a: None, raising=False)
    folder = _transform_folder(str(tmp_path / "run"))
    plugin = classFactory(qgis_iface)
    plugin.initGui()
    plugin._use_run_transform(folder)          # the dock's run_finished, before any editor
    editor = plugin.show_editor()
    assert editor.transform_file.filePath() == stages.files(folder)["transform"]
    assert editor.model.transform is not None
    plugin.unload()
