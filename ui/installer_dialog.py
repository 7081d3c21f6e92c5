"""The package installer dialog: what is missing, pip's output as it runs, Cancel, the outcome.

The work is installer.install.PackageInstaller's; this only shows it. Tests drive
`install()` / `cancel()` and read the widgets.
"""
import html

from qgis.gui import QgsFileWidget
from qgis.PyQt.QtCore import QCoreApplication
from qgis.PyQt.QtWidgets import (QDialog, QDialogButtonBox, QFormLayout, QLabel,
                                 QPlainTextEdit, QProgressBar, QPushButton, QVBoxLayout)

from ..installer.deps import check
from ..installer.install import PackageInstaller

GREEN, ORANGE, RED = "#1a7f37", "#b35900", "#c62828"


def tr(text):
    return QCoreApplication.translate("InstallerDialog", text)


def status_html(statuses):
    """The requirements as lines: ✓ name version, or ✗ name: what is wrong."""
    rows = []
    for s in statuses:
        mark, colour = ("✓", GREEN) if s.ok else ("✗", RED)
        rows.append(f"<span style='color:{colour}'>{mark}</span> {html.escape(s.message())}")
    return "<br>".join(rows)


class InstallerDialog(QDialog):
    def __init__(self, profile_dir, parent=None, python=None):
        super().__init__(parent)
        self.setObjectName("SemregInstallerDialog")
        self.setWindowTitle(tr("Semantic Registration — Python packages"))
        self.installer = PackageInstaller(profile_dir, python=python, parent=self)
        box = QVBoxLayout(self)
        intro = QLabel(tr("The plugin needs these Python packages in the Python QGIS runs. "
                          "Missing ones are installed with pip into a folder of your QGIS "
                          "profile, used by this plugin only:"))
        intro.setWordWrap(True)
        box.addWidget(intro)
        self.target_label = QLabel(
            f"<code>{html.escape(self.installer.target)}</code><br>"
            + tr("pip runs with {python}").format(
                python=f"<code>{html.escape(self.installer.python)}</code>"))
        self.target_label.setWordWrap(True)
        box.addWidget(self.target_label)
        self.status_label = QLabel()
        self.status_label.setWordWrap(True)
        box.addWidget(self.status_label)
        form = QFormLayout()
        self.wheel_folder = QgsFileWidget()
        self.wheel_folder.setStorageMode(QgsFileWidget.StorageMode.GetDirectory)
        self.wheel_folder.setToolTip(tr("Offline: install from this folder of wheels instead "
                                        "of PyPI (see the README)."))
        form.addRow(tr("Wheel folder (offline)"), self.wheel_folder)
        box.addLayout(form)
        self.progress = QProgressBar()
        self.progress.setRange(0, 100)
        box.addWidget(self.progress)
        self.log = QPlainTextEdit()
        self.log.setReadOnly(True)
        self.log.setMinimumHeight(160)
        box.addWidget(self.log, 1)
        self.outcome = QLabel()
        self.outcome.setWordWrap(True)
        self.outcome.setMinimumHeight(self.outcome.fontMetrics().lineSpacing() * 3)
        box.addWidget(self.outcome)
        buttons = QDialogButtonBox()
        self.install_button = QPushButton(tr("Install"))
        self.cancel_button = QPushButton(tr("Cancel"))
        self.close_button = QPushButton(tr("Close"))
        for button, role in ((self.install_button, QDialogButtonBox.ButtonRole.ActionRole),
                             (self.cancel_button, QDialogButtonBox.ButtonRole.ActionRole),
                             (self.close_button, QDialogButtonBox.ButtonRole.RejectRole)):
            buttons.addButton(button, role)
        self.install_button.clicked.connect(self.install)
        self.cancel_button.clicked.connect(self.cancel)
        self.close_button.clicked.connect(self.reject)
        box.addWidget(buttons)
        self.installer.output.connect(self.log.appendPlainText)
        self.installer.progress.connect(self.progress.setValue)
        self.installer.finished.connect(self._finished)
        self.resize(680, 640)
        self.refresh()

    def refresh(self):
        statuses = check()
        self.status_label.setText(status_html(statuses))
        self._set_running(False)
        return statuses

    def install(self):
        self.log.clear()
        self.outcome.setText(tr("Installing …"))
        self._set_running(True)
        self.installer.start(self.wheel_folder.filePath().strip() or None)

    def cancel(self):
        self.installer.cancel()

    def _set_running(self, running):
        self.install_button.setEnabled(not running)
        self.cancel_button.setEnabled(running)
        self.wheel_folder.setEnabled(not running)

    def _finished(self, ok, message):
        self._set_running(False)
        self.status_label.setText(status_html(check()))
        colour = GREEN if ok else RED
        self.outcome.setText(f"<b style='color:{colour}'>{html.escape(message)}</b>")

    def reject(self):
        if self.installer.is_running():  # closing the window is no way to leave pip half done
            self.installer.cancel()
        super().reject()
