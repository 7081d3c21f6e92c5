"""The plugin shell: registers the Processing provider (also headless, where iface is None),
and in the QGIS window adds the registration dock, the control-point editor and the package
installer. Nothing here imports an optional package: QGIS must load the plugin without them."""
import os

from qgis.core import Qgis, QgsApplication, QgsSettings
from qgis.PyQt.QtCore import QCoreApplication, QLocale, Qt, QTranslator
from qgis.PyQt.QtGui import QIcon
from qgis.PyQt.QtWidgets import QAction, QPushButton

from .installer.deps import problem_text, problems
from .processing.provider import SemregProvider

HERE = os.path.dirname(__file__)
MENU = "&Semantic Registration"
ICONS = os.path.join(HERE, "icons")


def tr(text):
    return QCoreApplication.translate("SemregPlugin", text)


def user_locale():
    """The two-letter language QGIS runs in (its own setting, else the system's)."""
    settings = QgsSettings()
    if settings.value("locale/overrideFlag", False, type=bool):
        name = settings.value("locale/userLocale", "") or ""
    else:
        name = QLocale.system().name()
    return (name or "en")[:2]


def load_translator(locale=None):
    """Install the plugin's .qm for `locale` (None when there is none for it)."""
    path = os.path.join(HERE, "i18n", f"semantic_registration_{locale or user_locale()}.qm")
    if not os.path.exists(path):
        return None
    translator = QTranslator()
    if not translator.load(path):
        return None
    QCoreApplication.installTranslator(translator)
    return translator


class SemregPlugin:
    def __init__(self, iface):
        self.iface = iface
        self.translator = load_translator()
        self.provider = None
        self.actions, self.toolbar_actions = [], []
        self.dock = None
        self.editor = None
        self.installer = None
        self.last_run_folder = ""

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
        self._add_action("semreg.svg", tr("Semantic Registration"),
                         tr("Open the registration panel: inputs, stages, results."),
                         self.show_dock)
        self._add_action("control_points.svg", tr("Control points"),
                         tr("Open the control-point editor: pick, move and delete pairs on "
                            "the map, residuals live."), self.show_editor)
        self._add_action("packages.svg", tr("Install Python packages…"),
                         tr("Check and install the Python packages the plugin needs."),
                         self.show_installer, toolbar=False)
        self._report_missing_packages()

    def _add_action(self, icon, text, tip, slot, toolbar=True):
        action = QAction(QIcon(os.path.join(ICONS, icon)), text, self.iface.mainWindow())
        action.setToolTip(tip)
        action.triggered.connect(slot)
        self.iface.addPluginToMenu(MENU, action)
        if toolbar:
            self.iface.addToolBarIcon(action)
            self.toolbar_actions.append(action)
        self.actions.append(action)
        return action

    def _report_missing_packages(self):
        """A message-bar line with an Install button, once per start, when packages lack."""
        unfit = problems()
        if not unfit:
            return
        bar = self.iface.messageBar()
        item = bar.createMessage(tr("Semantic Registration"), problem_text(unfit))
        button = QPushButton(tr("Install packages…"))
        button.clicked.connect(self.show_installer)
        item.layout().addWidget(button)
        bar.pushWidget(item, Qgis.MessageLevel.Warning, 0)

    def show_dock(self):
        """Show the registration dock (created on first use)."""
        if self.dock is None:
            from .ui.dock import RegistrationDock

            self.dock = RegistrationDock(self.iface, self.iface.mainWindow())
            self.dock.run_finished.connect(self._use_run_transform)
            self.dock.install_requested.connect(self.show_installer)
            self.iface.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.dock)
        self.dock.show()
        self.dock.raise_()
        return self.dock

    def show_editor(self):
        """Show the control-point editor (created on first use, on the latest run's
        transform)."""
        if self.editor is None:
            try:
                from .ui.control_points import ControlPointEditor
            except ImportError:   # the editor computes with shapely and the engine
                self._report_missing_packages()
                return self.show_installer()
            self.editor = ControlPointEditor(self.iface.mapCanvas(), self.iface,
                                             self.iface.mainWindow())
            self.iface.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.editor)
            self._use_run_transform(self.last_run_folder)
        self.editor.show()
        self.editor.raise_()
        return self.editor

    def show_installer(self):
        """The package installer dialog (non-modal; one at a time)."""
        from .ui.installer_dialog import InstallerDialog

        if self.installer is None:
            self.installer = InstallerDialog(QgsApplication.qgisSettingsDirPath(),
                                             self.iface.mainWindow())
        self.installer.show()
        self.installer.raise_()
        return self.installer

    def _use_run_transform(self, folder):
        """Residuals in the editor follow the transform of the latest run."""
        from .ui.stages import files

        if not folder:
            return
        self.last_run_folder = folder
        path = files(folder)["transform"]
        if self.editor is not None and os.path.exists(path):
            self.editor.transform_file.setFilePath(path)

    def unload(self):
        if self.iface is not None:
            for action in self.actions:
                self.iface.removePluginMenu(MENU, action)
            for action in self.toolbar_actions:
                self.iface.removeToolBarIcon(action)
            if self.dock is not None:
                self.dock.runner.shutdown()
            if self.editor is not None:
                self.editor.unload()
            if self.installer is not None:
                self.installer.installer.cancel()
                self.installer.deleteLater()
            for dock in (self.dock, self.editor):
                if dock is not None:
                    self.iface.removeDockWidget(dock)
                    dock.deleteLater()
        self.actions, self.toolbar_actions = [], []
        self.dock, self.editor, self.installer = None, None, None
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
        if self.translator is not None:
            QCoreApplication.removeTranslator(self.translator)
            self.translator = None
