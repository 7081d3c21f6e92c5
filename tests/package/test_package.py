"""The desktop user's way in: the plugin ZIP, a fresh QGIS profile, QGIS's own Python.

Runs the real `make package` code, the real qgis_process.bin of the system QGIS with the
system Python (/usr/bin/python3, no venv, none of the plugin's packages), and the real pip
against a local folder of wheels (offline: no index, no pip configuration).
"""
import json
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from .conftest import SYSTEM_PYTHON, script

QGIS_PROCESS = shutil.which("qgis_process.bin") or shutil.which("qgis_process")
NAME = "semantic_registration"
ALGORITHMS = ["applytransform", "assessaccuracy", "estimatetransform", "exporttrainingtiles",
              "filtermatches", "matchfeatures", "rasterizepointcloud", "register",
              "registerchain", "registercorridor", "segmentmarkings", "syntheticscene"]
# the user's pip configuration stays out of the offline install (this machine has one)
OFFLINE_ENV = {"PIP_CONFIG_FILE": os.devnull, "PIP_FIND_LINKS": None, "PIP_INDEX_URL": None,
               "PIP_EXTRA_INDEX_URL": None, "PIP_CONSTRAINT": None, "PYTHONPATH": None}

pytestmark = pytest.mark.slow
package = script("package")


@pytest.fixture(scope="session")
def plugin_zip(tmp_path_factory):
    """The ZIP as `make package` builds it."""
    return Path(package.build(str(tmp_path_factory.mktemp("dist"))))


def test_zip_follows_the_repository_rules(plugin_zip):
    assert package.check(str(plugin_zip)) == []
    assert plugin_zip.name == f"{NAME}.{package.version()}.zip"
    assert plugin_zip.stat().st_size <= 25_000_000
    with zipfile.ZipFile(plugin_zip) as zf:
        names = zf.namelist()
        meta = package.metadata(text=zf.read(f"{NAME}/metadata.txt").decode())
    assert {n.split("/")[0] for n in names} == {NAME}
    for shipped in ("__init__.py", "metadata.txt", "LICENSE", "requirements.txt",
                    "models/manifest.json", "models/aliked_lightglue.onnx",
                    "models/LICENSES/BSD-3-Clause-ALIKED.txt", "icons/semreg.svg",
                    "icons/control_points.svg", "i18n/semantic_registration_fr.qm",
                    "installer/deps.py", "processing/models/register_chain.model3"):
        assert f"{NAME}/{shipped}" in names, shipped
    for dev in ("tests/", "bench/", "tools/", "docs/", "scripts/", ".ci/", "Makefile",
                "pytest.ini", "requirements-dev.txt", ".gitignore",
                "i18n/semantic_registration_fr.ts"):
        assert not any(n.startswith(f"{NAME}/{dev}") for n in names), dev
    assert meta["version"] == package.version() and meta["qgisMinimumVersion"] == "3.22"
    assert meta["hasProcessingProvider"] == "yes" and meta["changelog"].strip()


def test_check_names_what_the_repository_rejects(plugin_zip, tmp_path):
    bad_zip = tmp_path / f"{NAME}.{package.version()}.zip"
    with zipfile.ZipFile(plugin_zip) as src, zipfile.ZipFile(bad_zip, "w") as out:
        for info in src.infolist():
            if info.filename.endswith(("/LICENSE", ".qm")):
                continue
            data = src.read(info)
            if info.filename.endswith("/metadata.txt"):
                data = b"\n".join(ln for ln in data.splitlines()
                                  if not ln.startswith(b"tracker="))
            out.writestr(info, data)
        out.writestr(f"{NAME}/tests/test_x.py", "")
        out.writestr(f"{NAME}/core/__pycache__/x.cpython-311.pyc", "")
        out.writestr("other/readme.txt", "")
    bad = "\n".join(package.check(str(bad_zip)))
    for expected in ("LICENSE is missing", "lacks tracker", "tests/test_x.py: a development",
                     "__pycache__", "top folders", "no compiled translation"):
        assert expected in bad, expected


def _system_has_packages():
    probe = subprocess.run([SYSTEM_PYTHON, "-c", "import laspy, cv2, onnxruntime, shapely"],
                           capture_output=True, env=_clean_env())
    return probe.returncode == 0


def _clean_env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "QGIS_PLUGINPATH", "PYTHONHOME")}
    env.update(extra)
    return env


class Profile:
    """A fresh QGIS configuration folder with the ZIP unpacked into its plugin folder."""

    def __init__(self, root, plugin_zip):
        self.config = root / "config"
        self.profile = self.config / "profiles" / "default"
        plugins = self.profile / "python" / "plugins"
        plugins.mkdir(parents=True)
        with zipfile.ZipFile(plugin_zip) as zf:
            zf.extractall(plugins)
        self.xdg = root / "xdg"
        self.xdg.mkdir(mode=0o700)

    def qgis_process(self, *args, timeout=600):
        """The system's qgis_process.bin with QGIS's own Python and this profile."""
        env = _clean_env(QGIS_CUSTOM_CONFIG_PATH=str(self.config), QT_QPA_PLATFORM="offscreen",
                         XDG_RUNTIME_DIR=str(self.xdg))
        return subprocess.run([QGIS_PROCESS, *args], env=env, capture_output=True, text=True,
                              timeout=timeout)


@pytest.fixture(scope="module")
def fresh_profile(plugin_zip, tmp_path_factory):
    if QGIS_PROCESS is None:
        pytest.skip("no qgis_process on this machine")
    if _system_has_packages():
        pytest.skip("QGIS's Python already has the plugin's packages: no absent-package case")
    profile = Profile(tmp_path_factory.mktemp("fresh"), plugin_zip)
    enabled = profile.qgis_process("plugins", "enable", NAME)
    assert enabled.returncode == 0, enabled.stderr
    return profile


def test_plugin_loads_without_its_packages(fresh_profile):
    listing = fresh_profile.qgis_process("--json", "list")
    assert listing.returncode == 0, listing.stderr
    assert "Traceback" not in listing.stderr + listing.stdout
    algs = json.loads(listing.stdout)["providers"]["semreg"]["algorithms"]
    assert sorted(a.split(":")[1] for a in algs) == ALGORITHMS
    assert algs["semreg:registerchain"]["name"] == "Register, stage by stage (model)"


def test_register_fails_naming_the_package_and_the_installer(fresh_profile, tmp_path):
    run = fresh_profile.qgis_process("run", "semreg:register", "--", "ORTHO=/none.tif",
                                     "POINTCLOUDS=/none.laz", f"OUTPUT_FOLDER={tmp_path / 'o'}")
    assert run.returncode != 0
    text = run.stdout + run.stderr
    assert "Traceback" not in text
    assert "needs the Python package" in text and "which is not installed" in text
    for name in ("laspy", "opencv-python-headless", "onnxruntime", "shapely"):
        assert name in text, name
    assert "Install Python packages" in text
    assert not (tmp_path / "o").exists()


def test_installer_offline_then_the_scene_registers(fresh_profile, wheelhouse, qgis_app,
                                                    test_scene, tmp_path):
    from qgis.PyQt.QtCore import QEventLoop, QTimer

    from semantic_registration.installer.deps import packages_folder
    from semantic_registration.installer.install import PackageInstaller

    installer = PackageInstaller(str(fresh_profile.profile), python=SYSTEM_PYTHON,
                                 env=OFFLINE_ENV)
    lines, outcome, loop = [], [], QEventLoop()
    installer.output.connect(lines.append)
    installer.finished.connect(lambda ok, msg: (outcome.append((ok, msg)), loop.quit()))
    installer.start(str(wheelhouse))
    QTimer.singleShot(900_000, loop.quit)
    loop.exec()
    log = "\n".join(lines)
    assert outcome and outcome[0][0], log
    target = Path(packages_folder(str(fresh_profile.profile)))
    assert target.is_dir() and not target.with_name(target.name + ".new").exists()
    assert "restart QGIS" in outcome[0][1]
    assert any(line.startswith("to install: laspy") for line in lines), log
    # numpy stays QGIS's own (GDAL is built against it): no second copy in the folder
    assert not (target / "numpy").exists() and "numpy" in " ".join(installer.report["pruned"])
    probe = subprocess.run(
        [SYSTEM_PYTHON, "-c", f"import sys; sys.path.insert(0, {str(target)!r}); "
         "import laspy, lazrs, CSF, cv2, onnxruntime, shapely, numpy; "
         "print(shapely.__file__, numpy.__file__)"],
        capture_output=True, text=True, env=_clean_env())
    assert probe.returncode == 0, probe.stderr
    shapely_file, numpy_file = probe.stdout.split()
    assert shapely_file.startswith(str(target)) and not numpy_file.startswith(str(target))
    # the plugin, started again, takes them from its folder: the scene registers
    folder = tmp_path / "run"
    run = fresh_profile.qgis_process(
        "--json", "run", "semreg:register", "--", f"ORTHO={test_scene['ortho']}",
        f"POINTCLOUDS={test_scene['pointcloud']}", f"OUTPUT_FOLDER={folder}")
    assert run.returncode == 0, run.stderr[-3000:]
    assert json.loads(run.stdout)["results"]["N_KEPT"] >= 6
    assert (folder / "transform.json").exists()


def test_cancelled_install_keeps_the_installed_folder(fresh_profile, wheelhouse, qgis_app):
    """Cancel while pip runs (a reinstall over the folder the test above filled): nothing is
    half-installed, the folder in use stays as it was."""
    from qgis.PyQt.QtCore import QEventLoop, QTimer

    from semantic_registration.installer.deps import packages_folder
    from semantic_registration.installer.install import PackageInstaller

    target = Path(packages_folder(str(fresh_profile.profile)))
    if not (target / "laspy").is_dir():
        pytest.skip("needs the installation of the test above")
    before = sorted(p.name for p in target.iterdir())
    installer = PackageInstaller(str(fresh_profile.profile), python=SYSTEM_PYTHON,
                                 env=OFFLINE_ENV)
    outcome, loop = [], QEventLoop()

    def line(text):
        if text.startswith("Processing ") and installer.is_running():
            installer.cancel()   # pip is at work: stop it

    installer.output.connect(line)
    installer.finished.connect(lambda ok, msg: (outcome.append((ok, msg)), loop.quit()))
    installer.start(str(wheelhouse))
    QTimer.singleShot(300_000, loop.quit)
    loop.exec()
    assert outcome == [(False, "cancelled; nothing was installed")]
    assert not installer.is_running()
    assert not Path(installer.staging).exists()
    assert sorted(p.name for p in target.iterdir()) == before
