"""Helpers of the packaging tests: the scripts as modules, README's desktop-install commands."""
import hashlib
import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SYSTEM_PYTHON = "/usr/bin/python3"


def script(name):
    """scripts/<name>.py as a module (the scripts are no package)."""
    spec = importlib.util.spec_from_file_location(f"semreg_{name}", REPO / "scripts" /
                                                  f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def readme_blocks():
    """The ```sh blocks of README's "Install into desktop QGIS", in order."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Install into desktop QGIS", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.*?)```", section, re.S)


def readme_block(word):
    """The one block of that section that mentions `word`."""
    found = [b for b in readme_blocks() if word in b]
    assert len(found) == 1, f"README's desktop section has {len(found)} blocks with {word!r}"
    return found[0]


@pytest.fixture(scope="session")
def wheelhouse():
    """README's offline recipe run as written, beside a copy of requirements.txt; kept
    between runs under /tmp, keyed by the recipe, the requirements and QGIS's numpy."""
    recipe = readme_block("pip wheel")
    numpy = subprocess.run([SYSTEM_PYTHON, "-c", "import numpy; print(numpy.__version__)"],
                           capture_output=True, text=True, check=True).stdout.strip()
    key = hashlib.sha256(recipe.encode() + (REPO / "requirements.txt").read_bytes()
                         + numpy.encode()).hexdigest()[:12]
    work = Path(f"/tmp/semreg-wheelhouse-{key}")
    if not (work / "complete").exists():
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        shutil.copy(REPO / "requirements.txt", work)
        subprocess.run(["bash", "-euo", "pipefail", "-c", recipe], cwd=work, check=True,
                       timeout=1800)
        (work / "complete").write_text("")
    return work / "wheels"
