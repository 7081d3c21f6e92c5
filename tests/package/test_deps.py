"""The dependency check: requirements.txt read and compared with what is installed, importing
nothing; real distribution metadata in real folders (no mocks)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from semantic_registration.installer import deps

REPO = Path(__file__).resolve().parents[2]
OPTIONAL = ("laspy", "lazrs", "CSF", "cv2", "onnxruntime", "shapely", "pyproj", "scipy")


def test_every_runtime_package_is_pinned_with_an_upper_bound():
    reqs, options = deps.parse_requirements()
    names = {r.name for r in reqs}
    assert {"laspy", "lazrs", "cloth-simulation-filter", "opencv-python-headless",
            "onnxruntime", "pyproj", "scipy", "shapely"} <= names
    for r in reqs:
        assert ">=" in r.specifier and "<" in r.specifier.replace("<=", ""), r.line
    assert "--no-binary shapely" in options
    # one file for all: setup.sh (make test) installs this very file
    assert "-r requirements.txt" in (REPO / "scripts" / "setup.sh").read_text()


@pytest.mark.parametrize("version, spec, ok", [
    ("2.7.0", ">=2.5,<2.8", True), ("2.8.0", ">=2.5,<2.8", False), ("2.4.9", ">=2.5", False),
    ("4.11.0.86", ">=4.8,<4.12", True), ("4.12.0.88", ">=4.8,<4.12", False),
    ("1.1.5", ">=1.1.5,<1.2", True), ("2.1.0rc1", "<2.2", True), ("1.32.0", "==1.32.*", True),
    ("1.33.0", "~=1.32.0", False), ("1.32.4", "~=1.32.0", True), ("3.4.1", "!=3.4.1", False)])
def test_version_ranges(version, spec, ok):
    assert deps.satisfies(version, spec) is ok


def _dist(site, name, version, files=()):
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (info / "RECORD").write_text("".join(f"{f},,\n" for f in files))
    for f in files:
        (site / f).parent.mkdir(parents=True, exist_ok=True)
        (site / f).write_text("")


def _req(line, modules):
    name = line.split("[")[0].split(">")[0].split("<")[0].split("=")[0]
    return deps.Requirement(name, line[len(name):], modules, line)


def test_status_on_a_folder_of_distributions(tmp_path):
    site = tmp_path / "site"
    _dist(site, "laspy", "2.4.0", ["laspy/__init__.py"])
    _dist(site, "shapely", "2.1.2", ["shapely/__init__.py", "shapely.libs/libgeos-1a2b.so"])
    _dist(site, "cloth-simulation-filter", "1.1.7", ["CSF.py"])
    path = [str(site)]
    old = deps.status(_req("laspy>=2.5,<2.8", ("laspy",)), path)
    assert not old.ok and "2.4.0 is outside the tested range >=2.5,<2.8" in old.message()
    missing = deps.status(_req("lazrs>=0.5,<0.9", ("lazrs",)), path)
    assert not missing.ok and missing.message() == "lazrs: missing"
    wheel = deps.status(_req("shapely>=2.0,<2.2", ("shapely",)), path)
    csf = deps.status(_req("cloth-simulation-filter>=1.1.5,<1.2", ("CSF",)), path)
    if sys.platform.startswith("linux"):
        assert not wheel.ok and "its own GEOS" in wheel.detail
        assert not csf.ok and "OpenMP" in csf.detail
    (site / "bare").mkdir()
    (site / "bare" / "__init__.py").write_text("")   # a package without pip metadata
    assert deps.status(_req("bare>=1,<2", ("bare",)), path).ok
    text = deps.problem_text([old, missing])
    assert "laspy: 2.4.0 is outside" in text and "Install Python packages" in text


def test_this_environment_passes_and_nothing_was_imported():
    """The check itself, in a fresh interpreter of the test venv: all fit, none imported."""
    code = ("import sys; sys.path.insert(0, %r); import deps; "
            "bad = deps.problems(); print([s.message() for s in bad]); "
            "print(sorted(m for m in %r if m in sys.modules))") % (
        str(REPO / "installer"), OPTIONAL)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == ["[]", "[]"]


def test_module_names_map_to_requirements():
    assert deps.module_requirement("cv2.dnn").name == "opencv-python-headless"
    assert deps.module_requirement("CSF").name == "cloth-simulation-filter"
    assert deps.module_requirement("osgeo") is None


def test_csf_runs_on_one_openmp_thread():
    """The installed CSF bundles the OpenMP runtime the ground filter sets to one thread."""
    import CSF

    from semantic_registration.core.rasterize import ground

    dist = deps._distribution("cloth-simulation-filter", sys.path)
    if sys.platform.startswith("linux"):
        assert deps.bundled_openmp(dist)
    runtime = ground._openmp_runtime(os.path.dirname(CSF.__file__))
    assert runtime is not None
    ground._one_thread(CSF)
    assert runtime.omp_get_max_threads() == 1


def test_packages_folder_is_the_profiles_and_goes_first(tmp_path):
    profile = tmp_path / "profiles" / "default"
    folder = deps.packages_folder(str(profile))
    assert folder.startswith(str(profile)) and "site-packages" not in folder
    os.makedirs(folder)
    saved = list(sys.path)
    try:
        assert deps.activate(str(profile)) == folder and sys.path[0] == folder
    finally:
        sys.path[:] = saved
