"""The "Semantic Registration" dock: inputs, method, stage-by-stage or full runs, results.

The widgets only collect values: `parameters()` turns them into a plain dict, ui.stages turns
that into Processing calls, and ui.runner runs those as background tasks. Slots call plain
methods (`run_stage`, `run_all`, `apply_transform`, `cancel`, `open_report`) that tests call
directly.
"""
import os
import time

from qgis.core import Qgis, QgsApplication, QgsMapLayerProxyModel, QgsMessageLog, QgsSettings
from qgis.gui import (QgsCollapsibleGroupBox, QgsDockWidget, QgsDoubleSpinBox, QgsFileWidget,
                      QgsMapLayerComboBox)
from qgis.PyQt.QtCore import QCoreApplication, QEvent, QObject, Qt, QUrl, pyqtSignal
from qgis.PyQt.QtGui import QDesktopServices
from qgis.PyQt.QtWidgets import (QAbstractSpinBox, QCheckBox, QComboBox, QFormLayout,
                                 QGridLayout, QGroupBox, QHBoxLayout, QLabel, QProgressBar,
                                 QPushButton, QScrollArea, QVBoxLayout, QWidget)

from ..installer.deps import problem_text, problems
from ..processing.base import first_missing, remove_empty_tree
from . import stages
from .layers import add_to_group, layer_path, remove_layers_of, run_group
from .runner import StepRunner
from .summary import folder_summary, summary_html, summary_line

TITLE = "Semantic Registration"
SETTINGS = "/semantic_registration/"
Level = Qgis.MessageLevel


def tr(text):
    return QCoreApplication.translate("RegistrationDock", text)


class WheelGuard(QObject):
    """Spin boxes and combo boxes take the mouse wheel only once clicked into: scrolling the
    dock over them must not change a value unseen. The wheel scrolls the dock instead."""

    def __init__(self, scroll_area):
        super().__init__(scroll_area)
        self.scroll_area = scroll_area

    def guard(self, widget):
        widget.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        widget.installEventFilter(self)

    def eventFilter(self, obj, event):  # noqa: N802 (Qt API name)
        if event.type() == QEvent.Type.Wheel and not obj.hasFocus():
            QCoreApplication.sendEvent(self.scroll_area.verticalScrollBar(), event)
            return True
        return False


class RegistrationDock(QgsDockWidget):
    run_finished = pyqtSignal(str)   # the output folder, after a successful run
    install_requested = pyqtSignal()  # the user asked for the package installer

    def __init__(self, iface=None, parent=None):
        super().__init__(TITLE, parent)
        self.setObjectName("SemanticRegistrationDock")
        self.iface = iface
        self.runner = StepRunner(self)
        self.last_results = {}
        self._running_folder = ""
        self._created_folder = ""    # the outermost folder a run creates ('' if none)
        self._run_started = 0.0
        self._current_step = None
        self._stage_buttons = {}
        self._build()
        self._restore_settings()
        self.runner.progress.connect(self._show_progress)
        self.runner.step_started.connect(self._step_started)
        self.runner.step_done.connect(self._load_step_layers)
        self.runner.finished.connect(self._run_ended)
        registry = QgsApplication.processingRegistry()
        registry.providerAdded.connect(self.update_buttons)
        registry.providerRemoved.connect(self.update_buttons)
        self.update_buttons()
        self.refresh_summary()

    # ---- widgets -------------------------------------------------------------------------

    def _build(self):
        body = QWidget()
        box = QVBoxLayout(body)
        box.addWidget(self._packages_box())
        box.addWidget(self._inputs_box())
        box.addWidget(self._method_box())
        box.addWidget(self._run_box())
        box.addWidget(self._result_box())
        box.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(body)
        self.setWidget(scroll)
        self.scroll_area = scroll
        guard = WheelGuard(scroll)
        for widget in body.findChildren(QAbstractSpinBox) + body.findChildren(QComboBox):
            guard.guard(widget)
        # wide enough for the stage buttons and the fields: no clipped text when docked
        scroll.setMinimumWidth(body.minimumSizeHint().width()
                               + scroll.verticalScrollBar().sizeHint().width()
                               + 2 * scroll.frameWidth())

    def _packages_box(self):
        """Shown only when Python packages are missing: what, and the way to install them."""
        self.packages_box = QGroupBox(tr("Python packages"))
        box = QVBoxLayout(self.packages_box)
        self.packages_label = QLabel()
        self.packages_label.setWordWrap(True)
        self.packages_label.setStyleSheet("color: #b35900")
        box.addWidget(self.packages_label)
        self.install_button = QPushButton(tr("Install packages…"))
        self.install_button.clicked.connect(self.install_requested.emit)
        box.addWidget(self.install_button)
        self.refresh_packages()
        return self.packages_box

    def refresh_packages(self):
        """Say which packages are missing or unfit (the box hides when none is)."""
        unfit = problems()
        self.packages_label.setText(problem_text(unfit) if unfit else "")
        self.packages_box.setVisible(bool(unfit))
        return unfit

    def _inputs_box(self):
        group = QGroupBox(tr("Inputs"))
        form = QFormLayout(group)
        self.ortho_combo = QgsMapLayerComboBox()
        self.ortho_combo.setFilters(QgsMapLayerProxyModel.Filter.RasterLayer)
        self.ortho_combo.setAllowEmptyLayer(True)
        self.ortho_combo.setToolTip(tr("The UAV orthophoto (reference)."))
        form.addRow(tr("Orthophoto"), self.ortho_combo)
        self.pc_files = QgsFileWidget()
        self.pc_files.setStorageMode(QgsFileWidget.StorageMode.GetMultipleFiles)
        self.pc_files.setFilter("LAS/LAZ point clouds (*.las *.laz *.LAS *.LAZ)")
        self.pc_files.setDialogTitle(tr("Point-cloud files of the drive"))
        self.pc_files.fileChanged.connect(self._remember_pointcloud_folder)
        form.addRow(tr("Point cloud files"), self.pc_files)
        self.pc_layer = QgsMapLayerComboBox()
        self.pc_layer.setFilters(QgsMapLayerProxyModel.Filter.PointCloudLayer)
        self.pc_layer.setAllowEmptyLayer(True)
        self.pc_layer.setToolTip(tr("Used when no file is chosen above: the layer's LAS/LAZ file."))
        form.addRow(tr("… or layer"), self.pc_layer)
        self.cp_combo = QgsMapLayerComboBox()
        self.cp_combo.setFilters(QgsMapLayerProxyModel.Filter.PointLayer)
        self.cp_combo.setAllowEmptyLayer(True)
        self.cp_combo.setToolTip("Control/check points to assess the result on (optional for "
                                 "a full run: the kept matches are used otherwise).")
        form.addRow(tr("Control points"), self.cp_combo)
        return group

    def _method_box(self):
        group = QGroupBox(tr("Method"))
        form = QFormLayout(group)
        self.preset = QComboBox()
        for key, (label, _) in stages.PRESETS.items():
            self.preset.addItem(label, key)
        self.preset.currentIndexChanged.connect(self.save_settings)
        form.addRow(tr("Preset"), self.preset)
        self.cell_size = QgsDoubleSpinBox()
        self.cell_size.setRange(0.0, 10.0)
        self.cell_size.setDecimals(3)
        self.cell_size.setSingleStep(0.01)
        self.cell_size.setSuffix(" m")
        self.cell_size.setSpecialValueText(tr("ortho's pixel size"))
        self.cell_size.setClearValue(0.0)
        form.addRow(tr("Cell size"), self.cell_size)
        self.output_folder = QgsFileWidget()
        self.output_folder.setStorageMode(QgsFileWidget.StorageMode.GetDirectory)
        self.output_folder.setDialogTitle(tr("Folder for the run's products"))
        self.output_folder.fileChanged.connect(self._folder_changed)
        form.addRow(tr("Output folder"), self.output_folder)
        form.addRow(self._advanced_box())
        return group

    def _advanced_box(self):
        group = QgsCollapsibleGroupBox(tr("Advanced"))
        group.setCollapsed(True)
        form = QFormLayout(group)
        self.max_offset = QgsDoubleSpinBox()
        self.max_offset.setRange(0.1, 100.0)
        self.max_offset.setValue(3.0)
        self.max_offset.setClearValue(3.0)
        self.max_offset.setSuffix(" m")
        form.addRow(tr("Largest offset"), self.max_offset)
        self.max_rotation = QgsDoubleSpinBox()
        self.max_rotation.setRange(0.0, 90.0)
        self.max_rotation.setValue(30.0)
        self.max_rotation.setClearValue(30.0)
        self.max_rotation.setSuffix(" °")
        form.addRow(tr("Largest rotation"), self.max_rotation)
        self.transform_model = QComboBox()
        for key, label in stages.enum_options("all", "MODEL"):
            self.transform_model.addItem(label, key)
        form.addRow(tr("Transform model"), self.transform_model)
        self.ground = QComboBox()
        for key, label in stages.enum_options("all", "GROUND"):
            self.ground.addItem(label, key)
        form.addRow(tr("Ground selection"), self.ground)
        self.segmentation = QComboBox()
        for key, label in stages.enum_options("all", "SEGMENTATION"):
            if key != "onnx":    # needs model files: Processing's dialog takes them
                self.segmentation.addItem(label, key)
        form.addRow(tr("Markings found by"), self.segmentation)
        self.drop_poor = QCheckBox(tr("Drop matches on long lines (poor anchors)"))
        form.addRow(self.drop_poor)
        self.accept_doubtful = QCheckBox(tr("Accept a transform the verification doubts"))
        self.accept_doubtful.setToolTip(tr(
            "Off: a doubtful verdict (markings that repeat, matches on one marking, a prior "
            "too tight) stops the run with its reasons. Turn on only after checking the "
            "result yourself. A failed verdict is never accepted."))
        form.addRow(self.accept_doubtful)
        self.write_registered = QCheckBox(tr("Full run also writes the registered LAZ"))
        form.addRow(self.write_registered)
        return group

    def _run_box(self):
        group = QGroupBox(tr("Run"))
        box = QVBoxLayout(group)
        grid = QGridLayout()
        for i, key in enumerate(stages.STAGES):
            button = QPushButton()
            button.clicked.connect(lambda _checked, k=key: self.run_stage(k))
            grid.addWidget(button, i // 3, i % 3)
            self._stage_buttons[key] = button
        box.addLayout(grid)
        self.run_all_button = QPushButton(tr("Run all stages"))
        self.run_all_button.setToolTip(tr("semreg:register: every stage in one background run."))
        self.run_all_button.clicked.connect(self.run_all)
        box.addWidget(self.run_all_button)
        self.corridor_button = QPushButton(tr("Register the whole drive (corridor)"))
        self.corridor_button.setToolTip(tr(
            "semreg:registercorridor: the drive cut into segments along its path, each "
            "registered and verified, then one correction that varies smoothly along the "
            "path; segments that fail are bridged from their neighbours and flagged."))
        self.corridor_button.clicked.connect(self.run_corridor)
        box.addWidget(self.corridor_button)
        row = QHBoxLayout()
        self.progress = QProgressBar()
        self.progress.setRange(0, 100)
        self.progress.setValue(0)
        row.addWidget(self.progress, 1)
        self.cancel_button = QPushButton(tr("Cancel"))
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel)
        row.addWidget(self.cancel_button)
        box.addLayout(row)
        self.status = QLabel(tr("Ready."))
        self.status.setWordWrap(True)
        box.addWidget(self.status)
        return group

    def _result_box(self):
        group = QGroupBox(tr("Result"))
        box = QVBoxLayout(group)
        self.summary_label = QLabel()
        self.summary_label.setWordWrap(True)
        box.addWidget(self.summary_label)
        row = QHBoxLayout()
        self.apply_button = QPushButton(tr("Apply to point cloud"))
        self.apply_button.setToolTip("semreg:applytransform: registered copies of the LAS/LAZ "
                                     "files in <output folder>/registered.")
        self.apply_button.clicked.connect(self.apply_transform)
        row.addWidget(self.apply_button)
        self.report_button = QPushButton(tr("Open report"))
        self.report_button.clicked.connect(self.open_report)
        row.addWidget(self.report_button)
        box.addLayout(row)
        return group

    # ---- parameters and settings ---------------------------------------------------------

    def parameters(self):
        """The dock's choices as a plain dict (what ui.stages builds the Processing calls from)."""
        chosen = [p for p in QgsFileWidget.splitFilePaths(self.pc_files.filePath()) if p]
        pc_layer = self.pc_layer.currentLayer()
        return {"ortho": layer_path(self.ortho_combo.currentLayer()),
                "pointclouds": chosen or ([layer_path(pc_layer)] if pc_layer else []),
                "control_points": layer_path(self.cp_combo.currentLayer()) or None,
                "preset": self.preset.currentData(),
                "cell_size": self.cell_size.value() or None,
                "output_folder": self.output_folder.filePath().strip(),
                "max_offset": self.max_offset.value(),
                "max_rotation": self.max_rotation.value(),
                "model": self.transform_model.currentData(), "ground": self.ground.currentData(),
                "segmentation": self.segmentation.currentData(),
                "drop_poor": self.drop_poor.isChecked(),
                "accept_doubtful": self.accept_doubtful.isChecked(),
                "write_registered": self.write_registered.isChecked()}

    def save_settings(self):
        s = QgsSettings()
        s.setValue(SETTINGS + "preset", self.preset.currentData())
        s.setValue(SETTINGS + "cell_size", self.cell_size.value())
        if self.output_folder.filePath():
            s.setValue(SETTINGS + "output_folder", self.output_folder.filePath())

    def _restore_settings(self):
        # read everything first: setting the preset saves the settings again
        s = QgsSettings()
        preset, cell, folder, pc_folder = (s.value(SETTINGS + key, default) for key, default in (
            ("preset", "fast"), ("cell_size", 0.0), ("output_folder", ""),
            ("pointcloud_folder", "")))
        self.cell_size.setValue(float(cell or 0.0))
        self.output_folder.setFilePath(folder)
        self.pc_files.setDefaultRoot(pc_folder)
        self.preset.setCurrentIndex(max(self.preset.findData(preset), 0))

    def _remember_pointcloud_folder(self, value):
        chosen = [p for p in QgsFileWidget.splitFilePaths(value) if p]
        if chosen:
            folder = os.path.dirname(chosen[0])
            QgsSettings().setValue(SETTINGS + "pointcloud_folder", folder)
            self.pc_files.setDefaultRoot(folder)

    # ---- runs ----------------------------------------------------------------------------

    def run_stage(self, key):
        """Start stage `key` (a key of ui.stages.STAGES, or 'all' / 'apply'); False if refused."""
        if self.runner.is_running():
            self.message("a run is in progress; wait for it or cancel it", Level.Warning)
            return False
        params = self.parameters()
        reason = stages.unavailable_reason(key)
        refusals = ([reason] if reason else []) + stages.missing_inputs(key, params)
        if refusals:
            self.message("; ".join(refusals), Level.Warning)
            return False
        self._warn_unsaved_control_points()
        try:
            steps = stages.stage_steps(key, params)
        except (ValueError, OSError, RuntimeError) as exc:
            self.message(str(exc), Level.Critical)
            return False
        self.save_settings()
        remove_layers_of(stages.written_files(steps))
        self.last_results = {}
        self._running_folder = params["output_folder"]
        self._created_folder = first_missing(self._running_folder)
        self._run_started = time.time() - 1.0   # file times are whole seconds on some systems
        self.progress.setValue(0)
        self._set_running(True)
        self.runner.start(steps)
        return True

    def run_all(self):
        return self.run_stage("all")

    def run_corridor(self):
        return self.run_stage("corridor")

    def apply_transform(self):
        return self.run_stage("apply")

    def cancel(self):
        if self.runner.is_running():
            self.status.setText(tr("Cancelling …"))
            self.runner.cancel()

    def _warn_unsaved_control_points(self):
        layer = self.cp_combo.currentLayer()
        if layer is not None and layer.isModified():
            self.message(f"{layer.name()} has unsaved edits; the stages read the saved file",
                         Level.Warning)

    def _load_step_layers(self, step, results):
        self.last_results.update(results)
        group = run_group(self._running_folder)
        for spec in step.layers:
            add_to_group(group, spec)

    def _step_started(self, step):
        self._current_step = step
        self.status.setText(tr("{step} …").format(step=step.label))

    def _show_progress(self, pct):
        """Progress bar and a status naming the stage at work (a full run is one step:
        its stage is the first whose files are not yet written in this run)."""
        self.progress.setValue(int(round(pct)))
        step = self._current_step
        if step is None:
            return
        text = step.label
        if step.alg_id == stages.ALGORITHMS["all"]:
            stage = stages.stage_at_work(self._running_folder, self._run_started)
            if stage:
                text = tr("{step}: {stage}").format(step=step.label, stage=stages.STAGES[stage])
        self.status.setText(f"{text} … {int(round(pct))} %")

    def _folder_changed(self, *_):
        if not self.runner.is_running():
            self.status.setText(tr("Ready."))   # a message about another folder is stale
        self.refresh_summary()

    def _run_ended(self, ok, message):
        self._set_running(False)
        self._current_step = None
        if not ok:
            self._remove_empty_folder()
        self.refresh_summary()
        if ok:
            self.status.setText(tr("Done."))
            files = self.last_results.get("OUTPUT_FILES")
            detail = ", ".join(files) if files else summary_line(self.summary())
            self.message(detail or "finished", Level.Success)
            self.run_finished.emit(self._running_folder)
        elif message == "cancelled":
            self.status.setText(tr("Cancelled; no partial output was kept."))
            self.progress.setValue(0)
            self.message("run cancelled", Level.Info)
        else:
            self.status.setText(message)
            self.message(message, Level.Critical)

    def _remove_empty_folder(self):
        """A failed run leaves no empty output folder that it created."""
        remove_empty_tree(self._created_folder)

    def _set_running(self, running):
        self.cancel_button.setEnabled(running)
        self.update_buttons(running=running)

    def update_buttons(self, *_, running=None):
        """Enable what can run now; tick the stages whose files are in the output folder."""
        running = self.runner.is_running() if running is None else running
        folder = self.output_folder.filePath().strip()
        for i, (key, button) in enumerate(self._stage_buttons.items()):
            reason = stages.unavailable_reason(key)
            button.setEnabled(not reason and not running)
            outdated = bool(folder) and stages.outdated(key, folder)
            tip = reason or stages.ALGORITHMS[key]
            if outdated:
                tip += tr(" — outdated: an earlier stage ran again since; run this one again")
            button.setToolTip(tip)
            mark = "✓ " if folder and stages.current(key, folder) else ""
            button.setText(f"{mark}{i + 1} {stages.STAGES[key]}")
        self.run_all_button.setEnabled(stages.available("all") and not running)
        self.corridor_button.setEnabled(stages.available("corridor") and not running)
        f = stages.files(folder) if folder else {}
        self.apply_button.setEnabled(bool(f) and os.path.exists(f["transform"]) and not running)
        self.report_button.setEnabled(self.report_path() is not None)

    # ---- results -------------------------------------------------------------------------

    def summary(self):
        """Figures of the output folder's products (ui.summary.folder_summary)."""
        folder = self.output_folder.filePath().strip()
        if not folder or not os.path.isdir(folder):
            return {}
        return folder_summary(folder, skip=stages.stale_files(folder))

    def refresh_summary(self, *_):
        self.summary_label.setText(summary_html(self.summary()))
        self.update_buttons()

    def report_path(self):
        """The folder's accuracy report, else its corridor report; None when neither is."""
        folder = self.output_folder.filePath().strip()
        if not folder:
            return None
        for path in (stages.files(folder)["report"],
                     stages.corridor_files(folder)["report"]):
            if os.path.exists(path):
                return path
        return None

    def open_report(self):
        path = self.report_path()
        if path is None:
            self.message("no report in the output folder yet; run the Assess stage",
                         Level.Warning)
            return False
        if not QDesktopServices.openUrl(QUrl.fromLocalFile(path)):
            self.message(tr("no web browser could be started; open the report yourself: "
                            "{path}").format(path=path), Level.Warning)
            return False
        return True

    def message(self, text, level=Level.Info):
        """To the QGIS log always, and to the message bar when there is a QGIS window."""
        QgsMessageLog.logMessage(text, TITLE, level)
        if self.iface is not None:
            self.iface.messageBar().pushMessage(TITLE, text, level, 8)

