"""README's "Install into desktop QGIS", command by command (the wheel recipe runs in the
wheelhouse fixture and feeds the installer test)."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import REPO, readme_block

QGIS_PROCESS = shutil.which("qgis_process.bin") or shutil.which("qgis_process")


def test_the_wheel_recipe_makes_a_complete_folder(wheelhouse):
    wheels = {p.name.split("-")[0].lower() for p in wheelhouse.glob("*.whl")}
    for name in ("laspy", "lazrs", "cloth_simulation_filter", "opencv_python_headless",
                 "onnxruntime", "shapely", "numpy"):
        assert name in wheels, name
    shapely = next(wheelhouse.glob("shapely-*.whl")).name
    assert "manylinux" not in shapely   # built here from source, against the system's GEOS


def test_the_apt_line_names_what_is_installed_here():
    line = readme_block("sudo apt install").replace("\\\n", " ")
    packages = line.split("sudo apt install", 1)[1].split()
    assert {"qgis", "python3-qgis", "libgeos-dev", "python3-pip"} <= set(packages)
    for pkg in packages:
        state = subprocess.run(["dpkg-query", "-W", "-f=${Status}", pkg], capture_output=True,
                               text=True).stdout
        assert "install ok installed" in state, pkg


@pytest.mark.skipif(QGIS_PROCESS is None, reason="no qgis_process")
def test_the_developer_link_in_a_new_home(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    env = dict(os.environ, HOME=str(home))
    subprocess.run(["bash", "-euo", "pipefail", "-c", readme_block("ln -sfn")], cwd=REPO,
                   env=env, check=True)
    link = home / ".local/share/QGIS/QGIS3/profiles/default/python/plugins/semantic_registration"
    assert link.is_symlink() and link.resolve() == REPO
    xdg = tmp_path / "xdg"
    xdg.mkdir(mode=0o700)
    qgis_env = {k: v for k, v in env.items() if k not in ("QGIS_PLUGINPATH", "PYTHONPATH")}
    qgis_env.update(QGIS_CUSTOM_CONFIG_PATH=str(home / ".local/share/QGIS/QGIS3"),
                    QT_QPA_PLATFORM="offscreen", XDG_RUNTIME_DIR=str(xdg))
    for args in (["plugins", "enable", "semantic_registration"], ["list"]):
        run = subprocess.run([QGIS_PROCESS, *args], env=qgis_env, capture_output=True,
                             text=True, timeout=300)
        assert run.returncode == 0, run.stderr
    assert "semreg:register" in run.stdout


def test_the_venv_route_names_an_existing_folder():
    text = (REPO / "README.md").read_text(encoding="utf-8").split(
        "## Install into desktop QGIS", 1)[1].split("\n## ", 1)[0]
    command = re.search(r"PYTHONPATH=\$\((.*?)\) qgis", text, re.S).group(1)
    command = command.replace(".venv/bin/python", sys.executable)
    site = subprocess.run(["bash", "-c", command], cwd=REPO, capture_output=True, text=True,
                          check=True).stdout.strip()
    assert Path(site).is_dir() and (Path(site) / "semantic_registration.pth").exists()
