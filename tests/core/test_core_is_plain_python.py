"""core/ is the engine for notebooks and Dask workers: it must never import qgis."""
import re
import subprocess
import sys
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / "core"


def test_no_qgis_import_in_core_sources():
    offenders = [str(p) for p in CORE.rglob("*.py")
                 if re.search(r"^\s*(from|import)\s+qgis\b", p.read_text(), re.MULTILINE)]
    assert offenders == []


def test_importing_every_core_module_loads_no_qgis():
    modules = sorted("semantic_registration.core." + ".".join(p.relative_to(CORE).with_suffix("")
                                                              .parts)
                     for p in CORE.rglob("*.py") if p.name != "__init__.py")
    code = ("import importlib, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(sorted(k for k in sys.modules if k == 'qgis' or k.startswith('qgis.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
