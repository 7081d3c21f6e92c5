"""Installs the plugin's packages with pip, run by the Python QGIS runs, into the plugin's
folder in the QGIS profile (never QGIS's site packages, never --user), in the background.

Steps, each a QProcess so the GUI stays responsive and Cancel can stop it:
  plan    deps.py under QGIS's Python: what is missing there, and numpy's version to keep
  pip     pip install --target <folder>.new (from PyPI, or --no-index from a wheel folder)
  finish  deps.py: drop copies of what QGIS has (numpy above all), import every module
then <folder>.new replaces <folder>: a failed or cancelled install leaves the old one intact.
"""
import json
import os
import re
import shutil
import sys

from qgis.PyQt.QtCore import QObject, QProcess, QProcessEnvironment, pyqtSignal

from . import deps

DEPS_SCRIPT = os.path.abspath(deps.__file__)
# pip's lines → how far the install is (pip prints no overall percentage)
PHASES = [(r"^(Collecting|Looking in|Processing) ", 10), (r"^\s*Downloading ", 25),
          (r"^(Building wheel|\s*Building wheel|Building wheels)", 45),
          (r"^Installing collected packages", 75), (r"^Successfully installed", 85)]


def pip_command(python, staging, plan, wheel_folder=None, constraints=None):
    """The pip call for a plan (see deps.plan)."""
    cmd = [python, "-m", "pip", "install", "--target", staging, "--no-input",
           "--disable-pip-version-check", "--progress-bar", "off"]
    options = list(plan["options"])
    if wheel_folder:
        # offline: the folder's wheels are taken as they are (a shapely wheel in it must have
        # been built from source on such a system: see README); finish checks it
        cmd += ["--no-index", "--find-links", wheel_folder]
        options = [o for o in options if not o.startswith("--no-binary")]
    if constraints:
        cmd += ["--constraint", constraints]
    for option in options:
        cmd += option.split()
    return cmd + plan["install"]


class PackageInstaller(QObject):
    """Runs plan → pip → finish; `finished(ok, message)` ends every start()."""

    output = pyqtSignal(str)         # a line of pip's (or our) output
    progress = pyqtSignal(int)       # 0..100
    finished = pyqtSignal(bool, str)

    def __init__(self, profile_dir, python=None, env=None, parent=None):
        """`env`: variables to set for pip (None as a value removes one), e.g. to keep the
        user's pip configuration out of an offline install."""
        super().__init__(parent)
        self.env = dict(env or {})
        self.target = deps.packages_folder(profile_dir)
        self.staging = self.target + ".new"
        self.python = python or deps.python_executable()
        self.process = None
        self.plan = None
        self.report = None
        self._step = None
        self._buffer = ""
        self._wheels = None

    def is_running(self):
        return self.process is not None

    def start(self, wheel_folder=None):
        if self.is_running():
            raise RuntimeError("an installation is already running")
        if wheel_folder and not os.path.isdir(wheel_folder):
            self.finished.emit(False, f"the wheel folder {wheel_folder} does not exist")
            return
        self._wheels, self.plan, self.report = wheel_folder or None, None, None
        shutil.rmtree(self.staging, ignore_errors=True)
        self.progress.emit(0)
        self._run("plan", [DEPS_SCRIPT, "plan", "--exclude", self.target])

    def cancel(self):
        """Stop the running step; nothing is installed (the staging folder is removed)."""
        process = self.process
        if process is not None:
            self._step = "cancelled"
            process.kill()
            process.waitForFinished(10000)
            self._cleanup()
            self._done(False, "cancelled; nothing was installed")

    # ---- steps ---------------------------------------------------------------------------

    def _run(self, step, args, program=None):
        self._step, self._buffer = step, ""
        process = QProcess(self)
        env = QProcessEnvironment.systemEnvironment()
        env.insert("PIP_DISABLE_PIP_VERSION_CHECK", "1")
        env.insert("PYTHONUNBUFFERED", "1")
        for name, value in self.env.items():
            if value is None:
                env.remove(name)
            else:
                env.insert(name, value)
        process.setProcessEnvironment(env)
        process.setProcessChannelMode(QProcess.ProcessChannelMode.SeparateChannels)
        # each slot gets its process: a killed one's late signals must not reach the next
        process.readyReadStandardError.connect(lambda: self._read_stderr(process))
        process.readyReadStandardOutput.connect(lambda: self._read_stdout(process))
        process.finished.connect(lambda code, status: self._step_finished(process, code,
                                                                          status))
        process.errorOccurred.connect(lambda error: self._process_error(process, error))
        self.process = process
        process.start(program or self.python, args)

    def _read_stdout(self, process):
        if process is not self.process:
            return
        text = bytes(process.readAllStandardOutput()).decode("utf-8", "replace")
        if self._step == "pip":
            self._lines(text)
        else:
            self._buffer += text

    def _read_stderr(self, process):
        if process is self.process:
            self._lines(bytes(process.readAllStandardError()).decode("utf-8", "replace"))

    def _lines(self, text):
        for line in text.splitlines():
            if not line.strip() or self._step in (None, "cancelled"):
                continue
            self.output.emit(line)
            for pattern, pct in PHASES:
                if self._step == "pip" and re.search(pattern, line):
                    self.progress.emit(pct)

    def _process_error(self, process, error):
        if process is self.process and error == QProcess.ProcessError.FailedToStart \
                and self._step not in (None, "cancelled"):
            self._step = None
            self.process = None
            self._done(False, f"could not start {self.python}: is this QGIS's Python?")

    def _step_finished(self, process, code, status):
        step = self._step
        if process is not self.process or step in (None, "cancelled"):
            return
        self._read_stdout(process)
        crashed = status != QProcess.ExitStatus.NormalExit
        self.process = None
        if crashed or code != 0:
            self._cleanup()
            what = {"plan": "checking the installed packages", "pip": "pip",
                    "finish": "checking the installed packages"}[step]
            self._done(False, f"{what} failed (exit code {code}); see the log above")
            return
        getattr(self, f"_after_{step}")()

    def _after_plan(self):
        self.plan = json.loads(self._buffer.strip().splitlines()[-1])
        if not self.plan["install"]:
            self._done(True, "every package is already installed; nothing to do")
            return
        self.output.emit("to install: " + ", ".join(self.plan["install"]))
        os.makedirs(os.path.dirname(self.target), exist_ok=True)
        constraints = os.path.join(os.path.dirname(self.target), "constraints.txt")
        with open(constraints, "w", encoding="utf-8") as fh:
            fh.write("\n".join(self.plan["constraints"]) + "\n")
        cmd = pip_command(self.python, self.staging, self.plan, self._wheels, constraints)
        self.output.emit("$ " + " ".join(cmd))
        self.progress.emit(5)
        self._run("pip", cmd[1:], cmd[0])

    def _after_pip(self):
        self.progress.emit(90)
        self.output.emit("checking that every module imports …")
        self._run("finish", [DEPS_SCRIPT, "finish", self.staging])

    def _after_finish(self):
        self.report = json.loads(self._buffer.strip().splitlines()[-1])
        if self.report["pruned"]:
            self.output.emit("kept QGIS's own: " + ", ".join(self.report["pruned"]))
        if not self.report["ok"]:
            self._cleanup()
            failed = [f"{m}: {e}" for m, e in self.report["failed"].items()]
            self._done(False, "the packages were installed but do not work here: "
                       + "; ".join(failed + self.report["unfit"]))
            return
        self._swap()
        self.progress.emit(100)
        self._done(True, f"installed into {self.target}; restart QGIS to use them")

    def _swap(self):
        old = self.target + ".old"
        shutil.rmtree(old, ignore_errors=True)
        if os.path.isdir(self.target):
            os.replace(self.target, old)
        os.replace(self.staging, self.target)
        # loaded libraries cannot be deleted on Windows: deps.activate removes it next start
        shutil.rmtree(old, ignore_errors=True)
        if self.target not in sys.path:
            sys.path.insert(0, self.target)

    def _cleanup(self):
        shutil.rmtree(self.staging, ignore_errors=True)

    def _done(self, ok, message):
        self._step = None
        self.process = None
        self.output.emit(message)
        self.finished.emit(ok, message)
