"""Shared fixtures. The plugin is imported as `semantic_registration` (scripts/setup.sh links it
into the venv), never under the checkout's folder name."""
import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REALDATA = REPO.parent / "shared" / "realdata" / "ign_montpellier"


@pytest.fixture(scope="session")
def realdata():
    """The IGN Montpellier sample (read in place from ../shared/realdata, never copied)."""
    if not REALDATA.is_dir():
        pytest.skip(f"real data folder {REALDATA} is absent")
    return REALDATA


@pytest.fixture(scope="session")
def test_scene(tmp_path_factory):
    """A small synthetic scene (seconds to make), shared by the tests of a session."""
    from semantic_registration.core.synthetic.scene import SceneParams, generate_scene

    folder = tmp_path_factory.mktemp("scene")
    return generate_scene(str(folder), SceneParams.test(seed=3))


@pytest.fixture(scope="session")
def semreg_provider(qgis_app, qgis_processing):
    """Our provider registered in the test QGIS, once."""
    from qgis.core import QgsApplication

    from semantic_registration.processing.provider import SemregProvider

    registry = QgsApplication.processingRegistry()
    provider = registry.providerById(SemregProvider.ID)
    if provider is None:
        provider = SemregProvider()
        assert registry.addProvider(provider)
    return provider


@pytest.fixture(scope="session")
def qgis_process(tmp_path_factory):
    """Run the real qgis_process (through scripts/semreg-process) with a private profile.

    Returns run(*args) -> (exit code, parsed JSON or None, stdout, stderr).
    """
    state = tmp_path_factory.mktemp("qgis_state")

    def run(*args, timeout=600):
        env = dict(os.environ, SEMREG_STATE=str(state))
        proc = subprocess.run([str(REPO / "scripts" / "semreg-process"), *args], env=env,
                              capture_output=True, text=True, timeout=timeout)
        try:
            doc = json.loads(proc.stdout)
        except json.JSONDecodeError:
            doc = None
        return proc.returncode, doc, proc.stdout, proc.stderr

    return run


@pytest.hookimpl(tryfirst=True)
def pytest_unconfigure(config):
    """Leave, with pytest's exit status, as soon as pytest has reported.

    After QgsApplication.exitQgis() a garbage collection of leftover Qt/QGIS wrappers can
    segfault: pytest's own unconfigure (unraisableexception's gc_collect_harder) did so in CI
    runs whose tests had all passed, turning them red. Everything is written by now.
    """
    import sys

    status = getattr(config, "_semreg_exitstatus", None)
    if status is None:        # no session ran (a usage error): let pytest end as it will
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(status))


@pytest.hookimpl(tryfirst=True)
def pytest_sessionfinish(session, exitstatus):
    """Keep the exit status, and collect no garbage from here on: QGIS has exited with the
    session's fixtures, and a collection during pytest's own cleanup (the tmp_path folders'
    removal) segfaulted the same way."""
    import gc

    gc.disable()
    session.config._semreg_exitstatus = exitstatus
