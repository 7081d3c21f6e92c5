"""Qt6 / QGIS 4 readiness, checked statically: Debian 12 brings QGIS 3.22 (Qt5) only, and no
QGIS 3.40+ or Qt6 build can be installed here. flake8-qgis's rules QGS1xx (imports through
qgis.PyQt, no qgis._core, `from qgis import processing`, exec not exec_) and QGS4xx (Qt5 API
that Qt6 removed or whose enums Qt6 scopes) run over the plugin as shipped."""
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PLUGIN = ["__init__.py", "plugin.py", "core", "processing", "ui", "installer"]
# QGS105 ("import iface instead of passing it") is style: the plugin gets iface from
# classFactory, which keeps it testable with pytest-qgis's iface
IGNORE = "QGS105"


def test_plugin_passes_the_qt6_and_import_rules():
    flake8 = Path(sys.executable).with_name("flake8")
    out = subprocess.run([str(flake8), "--select=QGS1,QGS3,QGS4", f"--extend-ignore={IGNORE}",
                          *PLUGIN], capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stdout + out.stderr

