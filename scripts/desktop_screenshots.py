"""Screenshots from the real QGIS desktop (under Xvfb): the package installer and the first
view after a full run from the dock.

usage: /usr/bin/python3 scripts/desktop_screenshots.py WHEEL_FOLDER [WORK_FOLDER]

WHEEL_FOLDER: a folder of wheels made by README's offline recipe. Two QGIS sessions on one
fresh profile with the plugin unpacked from a ZIP-like copy and QGIS's own Python:
  1. no packages yet: the installer dialog installs them from the folder; screenshot when done
  2. after the restart it asks for: the dock runs the demo scene; screenshot of the first view
Inside QGIS this file runs as `qgis --code` (SEMREG_SHOT says which session).
"""
import os
import shutil
import subprocess
import sys

# `qgis --code` runs this file without __file__: the outer run passes the checkout
REPO = os.environ.get("SEMREG_REPO") or os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))
DOCS = os.path.join(REPO, "docs")
SCREEN = "1600x1000"


# ---- inside QGIS ---------------------------------------------------------------------------

def _later(ms, fn):
    from qgis.PyQt.QtCore import QTimer

    QTimer.singleShot(ms, fn)


def _grab_screen(path):
    from qgis.PyQt.QtWidgets import QApplication

    QApplication.primaryScreen().grabWindow(0).save(path)
    print(f"desktop_screenshots: wrote {path}", flush=True)


def _quit():
    from qgis.core import QgsProject
    from qgis.PyQt.QtWidgets import QApplication

    QgsProject.instance().setDirty(False)
    QApplication.exit(0)


def _installer_session(iface, plugin):
    dialog = plugin.show_installer()
    dialog.move(420, 160)
    dialog.wheel_folder.setFilePath(os.environ["SEMREG_WHEELS"])

    def done(ok, message):
        print(f"desktop_screenshots: installer: {ok} {message}", flush=True)
        dialog.log.moveCursor(dialog.log.textCursor().MoveOperation.End)
        _later(1500, lambda: (_grab_screen(os.path.join(DOCS, "screenshot_installer.png")),
                              _quit()))

    dialog.installer.finished.connect(done)
    _later(1500, dialog.install)


def _run_session(iface, plugin):
    from qgis.core import QgsProject, QgsRasterLayer, QgsVectorLayer

    scene = os.environ["SEMREG_SCENE"]
    ortho = QgsRasterLayer(os.path.join(scene, "ortho.tif"), "ortho (UAV)")
    QgsProject.instance().setCrs(ortho.crs())
    control = QgsVectorLayer(os.path.join(scene, "control_points.gpkg"), "control points",
                             "ogr")
    QgsProject.instance().addMapLayer(control)
    QgsProject.instance().addMapLayer(ortho)
    dock = plugin.show_dock()
    dock.ortho_combo.setLayer(ortho)
    dock.pc_files.setFilePath(os.path.join(scene, "pointcloud.laz"))
    dock.cp_combo.setLayer(control)
    dock.output_folder.setFilePath(os.environ["SEMREG_RUN"])
    dock.max_rotation.setValue(3.0)   # the demo scene turns by 2° at most
    from qgis.PyQt.QtCore import Qt

    iface.mainWindow().resizeDocks([dock], [500], Qt.Orientation.Horizontal)

    def finished(ok, message):
        print(f"desktop_screenshots: run: {ok} {message}", flush=True)
        iface.mapCanvas().setExtent(ortho.extent().buffered(-6))
        iface.mapCanvas().refresh()
        _later(6000, lambda: (_grab_screen(os.path.join(DOCS, "screenshot_first_view.png")),
                              _quit()))

    dock.runner.finished.connect(finished)
    _later(2000, dock.run_all)


def in_qgis():
    import qgis.utils

    iface = qgis.utils.iface
    width, height = (int(v) for v in SCREEN.split("x"))
    iface.mainWindow().setGeometry(0, 0, width, height)   # Xvfb has no window manager
    plugin = qgis.utils.plugins["semantic_registration"]
    session = os.environ["SEMREG_SHOT"]
    _later(3000, lambda: (_installer_session if session == "installer" else _run_session)(
        iface, plugin))


# ---- outside: set up the profile and start QGIS twice --------------------------------------

def _qgis(work, session, extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "QGIS_PLUGINPATH") and not k.startswith("PIP_")}
    env.update(extra, SEMREG_SHOT=session, SEMREG_REPO=REPO,
               XDG_RUNTIME_DIR=os.path.join(work, "xdg"))
    env.pop("QT_QPA_PLATFORM", None)
    cmd = ["xvfb-run", "-a", "-s", f"-screen 0 {SCREEN}x24", "qgis", "--profiles-path",
           os.path.join(work, "qgis"), "--nologo", "--noversioncheck", "--code",
           os.path.join(REPO, "scripts", "desktop_screenshots.py")]
    subprocess.run(cmd, env=env, check=True, timeout=1800)


def main(wheels, work=None):
    work = os.path.abspath(work or "/tmp/semreg_desktop_shots")
    shutil.rmtree(work, ignore_errors=True)
    profile = os.path.join(work, "qgis", "profiles", "default")
    plugins = os.path.join(profile, "python", "plugins")
    os.makedirs(plugins)
    os.makedirs(os.path.join(work, "xdg"), mode=0o700)
    sys.path.insert(0, os.path.join(REPO, "scripts"))
    import package  # the plugin as the ZIP ships it

    zip_path = package.build(os.path.join(work, "dist"))
    subprocess.run([sys.executable, "-m", "zipfile", "-e", zip_path, plugins], check=True)
    os.makedirs(os.path.join(profile, "QGIS"))
    with open(os.path.join(profile, "QGIS", "QGIS3.ini"), "w", encoding="utf-8") as fh:
        fh.write("[PythonPlugins]\nsemantic_registration=true\n"
                 "[qgis]\nshowTips322=false\ncheckVersion=false\n")
    # the demo scene, made with the repository's venv (QGIS's Python has no packages yet)
    scene = os.path.join(work, "scene")
    subprocess.run([os.path.join(REPO, ".venv", "bin", "python"), "-c",
                    "import sys; from semantic_registration.core.synthetic.scene import "
                    "SceneParams, generate_scene; generate_scene(sys.argv[1], "
                    "SceneParams(seed=7, length=60.0, cell=0.03, density=1200.0))", scene],
                   check=True)
    _qgis(work, "installer", {"SEMREG_WHEELS": os.path.abspath(wheels),
                              "PIP_CONFIG_FILE": os.devnull})
    _qgis(work, "run", {"SEMREG_SCENE": scene, "SEMREG_RUN": os.path.join(work, "run")})


if os.environ.get("SEMREG_SHOT"):
    in_qgis()
elif __name__ == "__main__":
    main(*sys.argv[1:3])
