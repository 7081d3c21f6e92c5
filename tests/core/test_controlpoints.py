import pytest

from semantic_registration.core.controlpoints import (ControlPoint, read_gpkg, read_points_file,
                                                      write_gpkg, write_points_file)
from semantic_registration.core.errors import InputError
from semantic_registration.core.raster_io import crs_wkt

POINTS = [ControlPoint("A", 250010.5, 2650020.25, 250011.0, 2650019.5, True, "control", "manual"),
          ControlPoint("B", 250030.125, 2650040.5, 250030.0, 2650041.0, False, "check", "auto")]


def test_gpkg_round_trip_keeps_every_field(tmp_path):
    write_gpkg(tmp_path / "cp.gpkg", POINTS, crs_wkt("EPSG:3826"))
    back, crs = read_gpkg(tmp_path / "cp.gpkg")
    assert back == POINTS and "3826" in crs


def test_points_file_round_trip_as_qgis_reads_it(tmp_path):
    path = tmp_path / "cp.points"
    write_points_file(path, POINTS, crs_wkt("EPSG:3826"), residuals={"A": (0.03, -0.04)})
    lines = path.read_text().splitlines()
    assert lines[0].startswith("#CRS: PROJCS[") and lines[1] == \
        "mapX,mapY,sourceX,sourceY,enable,dX,dY,residual"
    assert lines[2].split(",")[5:] == ["0.03", "-0.04", "0.05"]
    back, crs = read_points_file(path)
    assert [(p.src_x, p.src_y, p.dst_x, p.dst_y, p.enabled) for p in back] == \
        [(p.src_x, p.src_y, p.dst_x, p.dst_y, p.enabled) for p in POINTS]
    assert "TWD97" in crs


def test_points_file_malformed_line_names_file_and_line(tmp_path):
    path = tmp_path / "bad.points"
    path.write_text("mapX,mapY,sourceX,sourceY,enable,dX,dY,residual\n1,2,3\n")
    with pytest.raises(InputError, match=r"bad.points: malformed line 2"):
        read_points_file(path)
