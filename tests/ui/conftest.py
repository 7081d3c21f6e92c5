"""Fixtures for the dock and control-point editor tests: real widgets, offscreen QGIS."""
import shutil

import pytest
from qgis.core import QgsApplication, QgsProject, QgsRasterLayer, QgsVectorLayer
from qgis.PyQt import sip
from qgis.PyQt.QtCore import QEventLoop, QTimer


def wait_for_run(runner, timeout_s=120):
    """Process events until the runner's `finished` arrives; returns (ok, message)."""
    outcome = []
    loop = QEventLoop()

    def done(ok, message):
        outcome.append((ok, message))
        loop.quit()

    runner.finished.connect(done)
    timer = QTimer()
    timer.setSingleShot(True)
    timer.timeout.connect(loop.quit)
    timer.start(int(timeout_s * 1000))
    if runner.is_running():
        loop.exec()
    runner.finished.disconnect(done)
    assert outcome, f"the run did not finish within {timeout_s} s"
    return outcome[0]


@pytest.fixture
def wait():
    """wait(runner, timeout_s) → (ok, message) of the run in progress."""
    return wait_for_run


@pytest.fixture
def ortho_layer(test_scene, qgis_new_project):
    layer = QgsRasterLayer(test_scene["ortho"], "ortho")
    assert layer.isValid()
    QgsProject.instance().addMapLayer(layer)
    return layer


@pytest.fixture
def dock(qgis_iface, semreg_provider, ortho_layer, test_scene, tmp_path):
    """The registration dock with the synthetic scene as inputs and a fresh output folder."""
    from semantic_registration.ui.dock import RegistrationDock

    widget = RegistrationDock(qgis_iface)
    widget.ortho_combo.setLayer(ortho_layer)
    widget.pc_files.setFilePath(test_scene["pointcloud"])
    widget.output_folder.setFilePath(str(tmp_path / "run"))
    yield widget
    if widget.runner.is_running():
        widget.cancel()
        wait_for_run(widget.runner)
    widget.deleteLater()


@pytest.fixture
def cp_layer(test_scene, tmp_path, qgis_new_project):
    """A copy of the scene's control points (15 pairs) as a project layer."""
    path = tmp_path / "control_points.gpkg"
    shutil.copy(test_scene["control_points"], path)
    layer = QgsVectorLayer(str(path), "control points", "ogr")
    assert layer.isValid()
    QgsProject.instance().addMapLayer(layer)
    return layer


@pytest.fixture
def editor(qgis_iface, qgis_canvas, qgis_parent, cp_layer):
    """The control-point editor on the copy, the canvas in the layer's CRS over the scene."""
    from semantic_registration.ui.control_points import ControlPointEditor

    qgis_canvas.setDestinationCrs(cp_layer.crs())
    qgis_parent.show()  # a hidden canvas keeps a stale output size (pixel ↔ map)
    QgsApplication.processEvents()
    qgis_canvas.setExtent(cp_layer.extent().buffered(5))
    widget = ControlPointEditor(qgis_canvas, qgis_iface)
    widget.layer_combo.setLayer(cp_layer)
    yield widget
    widget.unload()
    if not sip.isdeleted(cp_layer) and cp_layer.isEditable():   # a test may remove it
        cp_layer.rollBack()
    widget.deleteLater()
    # a visible canvas renders in the background: stop before the next test drops layers
    qgis_canvas.setLayers([])
    qgis_canvas.stopRendering()
    qgis_parent.hide()
