"""A failed run through Processing leaves no output folder it created (qgis_process users
found an empty one after each failure)."""
import pytest
from qgis.core import QgsProcessingException


def test_failed_register_leaves_no_empty_folder(semreg_provider, qgis_processing, test_scene,
                                                tmp_path):
    from qgis import processing

    broken = tmp_path / "broken.laz"
    broken.write_bytes(b"LASF")
    out = tmp_path / "new" / "run"
    with pytest.raises(QgsProcessingException, match="broken.laz cannot be read"):
        processing.run("semreg:register", {"ORTHO": test_scene["ortho"],
                                           "POINTCLOUDS": [str(broken)],
                                           "OUTPUT_FOLDER": str(out)})
    assert not (tmp_path / "new").exists()


def test_failed_run_keeps_a_folder_that_was_there(semreg_provider, qgis_processing,
                                                  test_scene, tmp_path):
    from qgis import processing

    broken = tmp_path / "broken.laz"
    broken.write_bytes(b"LASF")
    (tmp_path / "mine").mkdir()
    with pytest.raises(QgsProcessingException):
        processing.run("semreg:register", {"ORTHO": test_scene["ortho"],
                                           "POINTCLOUDS": [str(broken)],
                                           "OUTPUT_FOLDER": str(tmp_path / "mine")})
    assert (tmp_path / "mine").is_dir()
