"""The plugin shell: registers the Processing provider (also headless, where iface is None),
and in the QGIS window adds the registration dock and the control-point editor."""
import os

from qgis.core import QgsApplication
from qgis.PyQt.QtCore import Qt
from qgis.PyQt.QtGui import QIcon
from qgis.PyQt.QtWidgets import QAction

from .processing.provider import SemregProvider

MENU = "&Semantic Registration"
ICON = os.path.join(os.path.dirname(__file__), "icon.svg")


class SemregPlugin:
    def __init__(self, iface):
        self.iface = iface
        self.provider = None
        self.actions = []
        self.dock = None
        self.editor = None

    def initProcessing(self):  # noqa: N802 (QGIS API name)
        """Register the provider once; qgis_process calls only this, never initGui."""
        registry = QgsApplication.processingRegistry()
        if self.provider is None and registry.providerById(SemregProvider.ID) is None:
            provider = SemregProvider()
            # addProvider deletes the object when the id is taken; keep it only on success
            if registry.addProvider(provider):
                self.provider = provider

    def initGui(self):  # noqa: N802 (QGIS API name)
        self.initProcessing()
        if self.iface is None:
            return
        self._add_action("Semantic Registration", "Open the registration panel: inputs, "
                         "stages, results.", self.show_dock)
        self._add_action("Control points", "Open the control-point editor: pick, move and "
                         "delete pairs on the map, residuals live.", self.show_editor)

    def _add_action(self, text, tip, slot):
        action = QAction(QIcon(ICON), text, self.iface.mainWindow())
        action.setToolTip(tip)
        action.triggered.connect(slot)
        self.iface.addToolBarIcon(action)
        self.iface.addPluginToMenu(MENU, action)
        self.actions.append(action)
        return action

    def show_dock(self):
        """Show the registration dock (created on first use)."""
        if self.dock is None:
            from .ui.dock import RegistrationDock

            self.dock = RegistrationDock(self.iface, self.iface.mainWindow())
            self.dock.run_finished.connect(self._use_run_transform)
            self.iface.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.dock)
        self.dock.show()
        self.dock.raise_()
        return self.dock

    def show_editor(self):
        """Show the control-point editor (created on first use)."""
        if self.editor is None:
            from .ui.control_points import ControlPointEditor

            self.editor = ControlPointEditor(self.iface.mapCanvas(), self.iface,
                                             self.iface.mainWindow())
            self.iface.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.editor)
        self.editor.show()
        self.editor.raise_()
        return self.editor

    def _use_run_transform(self, folder):
        """Residuals in the editor follow the transform of the latest run."""
        from .ui.stages import files

        path = files(folder)["transform"]
        if self.editor is not None and os.path.exists(path):
            self.editor.transform_file.setFilePath(path)

    def unload(self):
        if self.iface is not None:
            for action in self.actions:
                self.iface.removePluginMenu(MENU, action)
                self.iface.removeToolBarIcon(action)
            if self.dock is not None:
                self.dock.runner.shutdown()
            if self.editor is not None:
                self.editor.unload()
            for dock in (self.dock, self.editor):
                if dock is not None:
                    self.iface.removeDockWidget(dock)
                    dock.deleteLater()
        self.actions, self.dock, self.editor = [], None, None
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
