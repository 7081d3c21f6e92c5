"""Translations: the .ts sources are current with the code, and the French .qm (compiled as
make package does) turns the dock and the algorithm names into French."""
import subprocess
import sys

from qgis.PyQt.QtCore import QCoreApplication, QTranslator

from .conftest import REPO, script


def test_ts_sources_are_current():
    run = subprocess.run([sys.executable, str(REPO / "scripts" / "i18n.py"), "--check"],
                         capture_output=True, text=True)
    assert run.returncode == 0, "run `make ts`:\n" + run.stderr


def test_french_dock_and_algorithm_names(qgis_app, semreg_provider, tmp_path):
    package = script("package")
    qm = tmp_path / package.compile_translations(str(tmp_path))[0]
    assert qm.name == "semantic_registration_fr.qm"
    translator = QTranslator()
    assert translator.load(str(qm))
    QCoreApplication.installTranslator(translator)
    try:
        from semantic_registration.processing.alg_register import RegisterAlgorithm
        from semantic_registration.ui.dock import RegistrationDock

        assert RegisterAlgorithm().displayName() == \
            "Recaler le nuage de points sur l'ortho (chaîne complète)"
        assert RegisterAlgorithm().group() == "Chaîne de traitement"
        assert semreg_provider.name() == "Recalage sémantique"
        dock = RegistrationDock()
        assert dock.run_all_button.text() == "Exécuter toutes les étapes"
        fresh = RegisterAlgorithm()   # options are labelled when an algorithm is made
        fresh.initAlgorithm()
        assert fresh.parameterDefinition("GROUND").options()[0] == \
            "Filtre par simulation de tissu (csf)"
        dock.deleteLater()
    finally:
        QCoreApplication.removeTranslator(translator)
    assert RegisterAlgorithm().displayName() == "Register point cloud to ortho (full run)"
