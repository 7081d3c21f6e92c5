"""semreg:rasterizepointcloud in a real QGIS: the output is a valid layer on the ortho grid."""
import numpy as np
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


def test_a_point_cloud_in_another_crs_is_rasterized_on_the_orthos_grid(semreg_provider,
                                                                       test_scene, tmp_path):
    """The scene's LAZ in UTM 51N against its TWD97 / TM2 ortho: the raster is in the ortho's
    CRS and holds the same intensity as the same-CRS run, cell for cell."""
    import processing
    from osgeo import gdal

    from semantic_registration.tests.core.crs_copies import reprojected

    (tmp_path / "utm").mkdir()
    utm = reprojected(test_scene["pointcloud"], tmp_path / "utm", 32651)
    runs = {name: processing.run("semreg:rasterizepointcloud",
                                 {"POINTCLOUDS": [cloud], "REFERENCE": test_scene["ortho"],
                                  "OUTPUT": str(tmp_path / f"{name}.tif")})["OUTPUT"]
            for name, cloud in (("same", test_scene["pointcloud"]), ("utm", utm))}
    same, moved = gdal.Open(runs["same"]), gdal.Open(runs["utm"])
    assert moved.GetSpatialRef().GetAuthorityCode(None) == "3826"
    # on the ortho's pixels; the moved data's box is the envelope of its corners, a little
    # larger: compare where the two grids overlap
    (x0, dx, _, y0, _, dy), (x1, _, _, y1, _, _) = same.GetGeoTransform(), moved.GetGeoTransform()
    col, row = (x0 - x1) / dx, (y0 - y1) / dy
    assert col == pytest.approx(round(col), abs=1e-6) and row == pytest.approx(round(row), abs=1e-6)
    a = same.GetRasterBand(1).ReadAsArray()
    b = moved.GetRasterBand(1).ReadAsArray(round(col), round(row), a.shape[1], a.shape[0])
    both = (a != -9999) & (b != -9999)
    assert both.sum() > 0.95 * (a != -9999).sum()
    # PROJ there and back moves a point by far less than a cell, yet by the LAS file's
    # millimetre rounding a point on a cell's edge may change cells: most cells agree
    # exactly, and the rest by little
    assert np.mean(np.isclose(a[both], b[both], rtol=1e-3)) > 0.9
    assert np.mean(b[both]) == pytest.approx(np.mean(a[both]), rel=0.01)


def test_rasterize_bad_file_fails_cleanly(semreg_provider, tmp_path):
    import processing

    bad = tmp_path / "broken.laz"
    bad.write_bytes(b"LASF" + b"\0" * 100)
    with pytest.raises(QgsProcessingException, match="broken.laz"):
        processing.run("semreg:rasterizepointcloud", {"POINTCLOUDS": [str(bad)],
                                                       "CELL_SIZE": 0.1,
                                                       "OUTPUT": str(tmp_path / "o.tif")})
    assert not (tmp_path / "o.tif").exists()
