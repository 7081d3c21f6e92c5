"""README screenshots, rendered by the plugin's own widgets around a real QGIS map canvas.

usage: QT_QPA_PLATFORM=offscreen .venv/bin/python scripts/screenshots.py [WORK_FOLDER]
   or: xvfb-run -a .venv/bin/python scripts/screenshots.py [WORK_FOLDER]

Generates a synthetic demo scene, runs the registration through the dock exactly as a user
would (background tasks: the full run when semreg:register is available, else stage by
stage), then grabs docs/screenshot_dock.png (the dock with the finished run beside the map)
and docs/screenshot_control_points.png (the control-point editor beside the map).
"""
import os
import shutil
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = os.path.join(REPO, "docs")
SIZE = (1500, 1060)
MENUS = ["&Project", "&Edit", "&View", "&Layer", "&Settings", "&Plugins", "Vect&or",
         "&Raster", "&Database", "&Web", "&Mesh", "Pro&cessing", "&Help"]
TOOLS = ["mActionFileNew.svg", "mActionFileOpen.svg", "mActionFileSave.svg", None,
         "mActionPan.svg", "mActionZoomIn.svg", "mActionZoomOut.svg",
         "mActionZoomFullExtent.svg", "mActionZoomToLayer.svg", None, "mActionIdentify.svg",
         "mActionSelectRectangle.svg", "mActionMeasure.svg"]


def start_qgis(profile):
    """A GUI QgsApplication (offscreen is fine) with Processing and our provider."""
    os.environ.setdefault("QGIS_CUSTOM_CONFIG_PATH", profile)
    from qgis.core import QgsApplication

    QgsApplication.setPrefixPath("/usr", True)
    app = QgsApplication([], True)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    from processing.core.Processing import Processing

    from semantic_registration.processing.provider import SemregProvider

    Processing.initialize()
    provider = SemregProvider()
    QgsApplication.processingRegistry().addProvider(provider)
    return app, provider


class Workspace:
    """A main window laid out like QGIS: menus, toolbars, layers panel, canvas, status bar."""

    def __init__(self):
        from qgis.core import QgsApplication, QgsLayerTreeModel, QgsProject
        from qgis.gui import (QgsLayerTreeMapCanvasBridge, QgsLayerTreeView, QgsMapCanvas,
                              QgsMessageBar)
        from qgis.PyQt.QtCore import Qt
        from qgis.PyQt.QtGui import QColor, QIcon
        from qgis.PyQt.QtWidgets import (QAction, QDockWidget, QLabel, QMainWindow, QToolBar,
                                         QVBoxLayout, QWidget)

        self.window = QMainWindow()
        self.window.setWindowTitle("Semantic Registration demo — QGIS")
        for title in MENUS:
            self.window.menuBar().addMenu(title)
        bar = QToolBar("Map navigation")
        for name in TOOLS:
            if name is None:
                bar.addSeparator()
            else:
                bar.addAction(QAction(QgsApplication.getThemeIcon(name), "", self.window))
        self.window.addToolBar(bar)
        plugins = QToolBar("Plugins")
        icon = QIcon(os.path.join(REPO, "icons", "semreg.svg"))
        for text in ("Semantic Registration", "Control points"):
            plugins.addAction(QAction(icon, text, self.window))
        self.window.addToolBar(plugins)

        self.canvas = QgsMapCanvas()
        self.canvas.setCanvasColor(QColor("white"))
        self.message_bar = QgsMessageBar()
        centre = QWidget()
        box = QVBoxLayout(centre)
        box.setContentsMargins(0, 0, 0, 0)
        box.addWidget(self.message_bar)
        box.addWidget(self.canvas, 1)
        self.window.setCentralWidget(centre)

        root = QgsProject.instance().layerTreeRoot()
        self.bridge = QgsLayerTreeMapCanvasBridge(root, self.canvas)
        self.tree_model = QgsLayerTreeModel(root)  # the view does not own its model
        self.tree_model.setFlag(QgsLayerTreeModel.Flag.AllowNodeChangeVisibility)
        self.tree_model.setFlag(QgsLayerTreeModel.Flag.ShowLegendAsTree)
        self.tree = QgsLayerTreeView()
        self.tree.setModel(self.tree_model)
        layers = QDockWidget("Layers")
        layers.setObjectName("Layers")
        layers.setWidget(self.tree)
        self.window.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, layers)
        self.layers_dock = layers
        self.status = QLabel()
        self.window.statusBar().addPermanentWidget(self.status)

    # the few iface calls the plugin's widgets make
    def messageBar(self):  # noqa: N802 (QgisInterface API)
        return self.message_bar

    def mapCanvas(self):  # noqa: N802 (QgisInterface API)
        return self.canvas

    def mainWindow(self):  # noqa: N802 (QgisInterface API)
        return self.window

    def show(self, docks):
        """Show the window with `docks` ({dock: (area, size)}) laid out."""
        from qgis.PyQt.QtCore import Qt

        self.window.resize(*SIZE)
        self.window.show()
        settle()
        self.window.resizeDocks([self.layers_dock], [290], Qt.Orientation.Horizontal)
        for dock, (area, size) in docks.items():
            across = area in (Qt.DockWidgetArea.LeftDockWidgetArea,
                              Qt.DockWidgetArea.RightDockWidgetArea)
            self.window.resizeDocks([dock], [size], Qt.Orientation.Horizontal if across else
                                    Qt.Orientation.Vertical)
        settle()

    def render(self):
        """Wait until the canvas has drawn every layer at its final size."""
        from qgis.core import QgsProject

        self.canvas.setDestinationCrs(QgsProject.instance().crs())
        settle(800)  # the canvas redraws 500 ms after its last resize
        drawn = []
        self.canvas.mapCanvasRefreshed.connect(lambda: drawn.append(True))
        self.canvas.refresh()
        while not drawn or self.canvas.isDrawing():
            settle(100)
        crs = self.canvas.mapSettings().destinationCrs()
        centre = self.canvas.extent().center()
        self.status.setText(f"Coordinate  {centre.x():.2f}, {centre.y():.2f}     Scale  "
                            f"1:{self.canvas.scale():,.0f}     {crs.authid()}")
        settle()

    def close(self):
        """Delete the window (and the docks in it) while Qt is still up."""
        from qgis.core import QgsProject
        from qgis.PyQt.QtCore import QCoreApplication, QEvent
        from qgis.PyQt.QtWidgets import QApplication

        self.window.close()
        self.window.deleteLater()
        QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
        QgsProject.instance().clear()
        QApplication.processEvents()

    def grab(self, path):
        self.render()
        self.window.grab().save(path)
        print(f"screenshots: wrote {path}")


def settle(ms=300):
    """Let queued events (resizes, scheduled refreshes, repaints) run for `ms`."""
    from qgis.PyQt.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def wait_for(runner, timeout_s=1800):
    from qgis.PyQt.QtCore import QEventLoop, QTimer

    result = []
    loop = QEventLoop()
    runner.finished.connect(lambda ok, message: (result.append((ok, message)), loop.quit()))
    QTimer.singleShot(timeout_s * 1000, loop.quit)
    if runner.is_running():
        loop.exec()
    return result[0] if result else (False, "timed out")


def make_scene(folder):
    from semantic_registration.core.synthetic.scene import SceneParams, generate_scene

    print("screenshots: generating the demo scene …")
    return generate_scene(os.path.join(folder, "scene"),
                          SceneParams(seed=7, length=60.0, cell=0.03, density=1200.0))


def load_inputs(scene, folder):
    """The ortho and a working copy of the control points in the project, as a user has."""
    from qgis.core import QgsProject, QgsRasterLayer, QgsVectorLayer

    from semantic_registration.processing.styles import style_control_points

    project = QgsProject.instance()
    ortho = QgsRasterLayer(scene["ortho"], "ortho (UAV)")
    project.setCrs(ortho.crs())
    cp_path = os.path.join(folder, "control_points.gpkg")
    shutil.copy(scene["control_points"], cp_path)
    control = QgsVectorLayer(cp_path, "control points", "ogr")
    style_control_points(control)
    project.addMapLayer(control)
    project.addMapLayer(ortho)
    return ortho, control


def run_pipeline(dock):
    """The full run when available, else every available stage in order."""
    from semantic_registration.ui import stages

    keys = ["all"] if stages.available("all") else list(stages.STAGES)
    for key in keys:
        if not stages.available(key):
            print(f"screenshots: {stages.ALGORITHMS[key]} is not registered; stopping there")
            break
        print(f"screenshots: running {key} …")
        if not dock.run_stage(key):
            print(f"screenshots: {key} could not start: {dock.status.text()}")
            break
        ok, message = wait_for(dock.runner)
        if not ok:
            print(f"screenshots: {key} failed: {message}")
            break


def layer_node(name):
    from qgis.core import QgsProject

    root = QgsProject.instance().layerTreeRoot()
    return next(n for n in root.findLayers() if n.layer() and n.layer().name() == name)


def set_visible(names, visible):
    for name in names:
        try:
            layer_node(name).setItemVisibilityChecked(visible)
        except StopIteration:
            pass


def collapse_legends(view):
    """Layer legends folded, groups open: the layers panel as a user tidies it."""
    from qgis.core import QgsProject

    root = QgsProject.instance().layerTreeRoot()
    for node in root.findLayers():
        view.collapse(view.node2index(node))
    for group in root.findGroups():
        view.expand(view.node2index(group))


def raise_to_top(layer):
    """Move a layer to the top of the layer tree (as a user drags it)."""
    from qgis.core import QgsProject

    root = QgsProject.instance().layerTreeRoot()
    node = root.findLayer(layer.id())
    clone = node.clone()
    root.insertChildNode(0, clone)
    node.parent().removeChildNode(node)


def dock_screenshot(ws, scene, folder):
    from qgis.PyQt.QtCore import Qt

    from semantic_registration.ui.dock import RegistrationDock

    ortho, control = load_inputs(scene, folder)
    dock = RegistrationDock(ws)
    ws.window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, dock)
    dock.ortho_combo.setLayer(ortho)
    dock.pc_files.setFilePath(scene["pointcloud"])
    dock.cp_combo.setLayer(control)
    dock.output_folder.setFilePath(os.path.join(folder, "run"))
    ws.show({dock: (Qt.DockWidgetArea.RightDockWidgetArea, 470)})
    run_pipeline(dock)
    raise_to_top(control)
    # what an analyst looks at after a run: matches and markings over the ortho
    set_visible(["Intensity (point cloud)", "Intensity markings", "All matches",
                 "Match residuals (×100)"], False)
    collapse_legends(ws.tree)
    ws.canvas.setExtent(ortho.extent().buffered(-4))
    ws.grab(os.path.join(DOCS, "screenshot_dock.png"))
    return dock, control


def control_points_screenshot(ws, dock, control, folder):
    from qgis.core import QgsPointXY, QgsRectangle
    from qgis.PyQt.QtCore import Qt

    from semantic_registration.ui.control_points import ControlPointEditor
    from semantic_registration.ui.stages import files

    dock.hide()
    ws.message_bar.clearWidgets()
    editor = ControlPointEditor(ws.canvas, ws)
    area = Qt.DockWidgetArea.BottomDockWidgetArea
    ws.window.addDockWidget(area, editor)
    editor.layer_combo.setLayer(control)
    editor.match_combo.setLayer(layer_node("Kept matches").layer())
    transform = files(os.path.join(folder, "run"))["transform"]
    if os.path.exists(transform):
        editor.transform_file.setFilePath(transform)
    set_visible(["Ortho markings", "Kept matches", "Rejected matches",
                 "Match residuals (×100)"], False)
    # the intensity raster half transparent over the ortho: the misalignment shows twice
    set_visible(["Intensity (point cloud)"], True)
    layer_node("Intensity (point cloud)").layer().setOpacity(0.5)
    editor.set_picking(True)
    ws.show({editor: (area, 330)})
    # zoom on the pair nearest the scene's centre and start another one: its source end
    # clicked on the intensity raster, the ortho end still to come
    centre = ws.canvas.fullExtent().center()
    points = editor.model.points()
    p = min(points, key=lambda q: (q.dst_x - centre.x()) ** 2 + (q.dst_y - centre.y()) ** 2)
    ws.canvas.setExtent(QgsRectangle(p.dst_x - 12, p.dst_y - 5, p.dst_x + 12, p.dst_y + 5))
    editor.tool.add_source_point(QgsPointXY(p.dst_x + 3.1, p.dst_y - 1.6))
    editor.table.selectRow(points.index(p))
    ws.grab(os.path.join(DOCS, "screenshot_control_points.png"))


def main(folder=None):
    folder = folder or tempfile.mkdtemp(prefix="semreg_screens_")
    os.makedirs(folder, exist_ok=True)
    os.makedirs(DOCS, exist_ok=True)
    app, provider = start_qgis(os.path.join(folder, "profile"))
    ws = Workspace()
    scene = make_scene(folder)
    dock, control = dock_screenshot(ws, scene, folder)
    control_points_screenshot(ws, dock, control, folder)
    ws.close()
    app.exitQgis()


if __name__ == "__main__":
    main(*sys.argv[1:2])
