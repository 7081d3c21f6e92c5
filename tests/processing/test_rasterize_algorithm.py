"""semreg:rasterizepointcloud in a real QGIS: the output is a valid layer on the ortho grid."""
import pytest
from qgis.core import QgsProcessingException, QgsRasterLayer


def test_rasterize_on_the_ortho_grid(semreg_provider, test_scene, tmp_path):
    import processing

    out = processing.run("semreg:rasterizepointcloud",
                         {"POINTCLOUDS": [test_scene["pointcloud"]],
                          "REFERENCE": test_scene["ortho"], "OUTPUT": str(tmp_path / "i.tif")})
    layer, ortho = QgsRasterLayer(out["OUTPUT"], "i"), QgsRasterLayer(test_scene["ortho"], "o")
    assert layer.isValid() and layer.bandCount() == 2
    assert layer.rasterUnitsPerPixelX() == pytest.approx(ortho.rasterUnitsPerPixelX())
    ox, oy = ortho.extent().xMinimum(), ortho.extent().yMaximum()
    dx = (layer.extent().xMinimum() - ox) / ortho.rasterUnitsPerPixelX()
    dy = (oy - layer.extent().yMaximum()) / ortho.rasterUnitsPerPixelY()
    assert dx == pytest.approx(round(dx), abs=1e-6) and dy == pytest.approx(round(dy), abs=1e-6)
    assert 0 < out["GROUND_POINTS"] < out["POINTS_READ"] and out["CELLS_WITH_DATA"] > 0
    assert out["CELLS_FILLED"] >= 0


def test_rasterize_bad_file_fails_cleanly(semreg_provider, tmp_path):
    import processing

    bad = tmp_path / "broken.laz"
    bad.write_bytes(b"LASF" + b"\0" * 100)
    with pytest.raises(QgsProcessingException, match="broken.laz"):
        processing.run("semreg:rasterizepointcloud", {"POINTCLOUDS": [str(bad)],
                                                       "CELL_SIZE": 0.1,
                                                       "OUTPUT": str(tmp_path / "o.tif")})
    assert not (tmp_path / "o.tif").exists()
