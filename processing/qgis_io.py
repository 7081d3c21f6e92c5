"""Where QGIS types meet the engine: layers and parameters → core objects and file paths."""
import numpy as np
from qgis.core import QgsProcessingException

from ..core.controlpoints import FIELDS as CP_FIELDS
from ..core.controlpoints import ControlPoint
from ..core.matches import Matches


def _field_values(source, names, what):
    fields = source.fields().names()
    missing = [n for n in names if n not in fields]
    if missing:
        raise QgsProcessingException(
            f"{what} layer {source.sourceName()} lacks the fields {', '.join(missing)}; "
            f"it needs {', '.join(names)} (see DESIGN.md)")
    return [[f[n] for n in names] for f in source.getFeatures()]


def matches_from_source(source, only_kept=False):
    """A Matches table from a match layer (fields per DESIGN.md)."""
    names = ["src_x", "src_y", "dst_x", "dst_y", "score", "src_class", "dst_class", "method"]
    has_status = "status" in source.fields().names()
    rows = _field_values(source, names + (["status"] if has_status else []), "match")
    if only_kept and has_status:
        rows = [r for r in rows if r[-1] in ("kept", "", None)]
    arr = np.array([[float(v) for v in r[:4]] for r in rows]).reshape(-1, 4)
    num = lambda k, typ: np.array([typ(r[k] or 0) for r in rows], dtype=typ)  # noqa: E731
    return Matches(arr[:, :2], arr[:, 2:], num(4, float), num(5, int), num(6, int),
                   [str(r[7] or "") for r in rows])


def control_points_from_source(source):
    """ControlPoint objects from a control-point layer (DESIGN.md schema)."""
    names = [n for n, _ in CP_FIELDS]
    points = []
    for r in _field_values(source, names, "control-point"):
        points.append(ControlPoint(str(r[0]), float(r[1]), float(r[2]), float(r[3]),
                                   float(r[4]), bool(r[5]), str(r[6] or "control"),
                                   str(r[7] or "manual")))
    return points


def raster_file(alg, parameters, name, context):
    """The file path of a raster parameter (GDAL reads it directly)."""
    layer = alg.parameterAsRasterLayer(parameters, name, context)
    if layer is None:
        raise QgsProcessingException(alg.invalidRasterError(parameters, name))
    return layer.source().split("|")[0]


def optional_raster_file(alg, parameters, name, context):
    """raster_file of an optional raster parameter; None when it is not given."""
    if parameters.get(name) in (None, ""):
        return None
    return raster_file(alg, parameters, name, context)


def crs_strings(crs):
    """(authority id or WKT, WKT) of a QgsCoordinateReferenceSystem."""
    wkt = crs.toWkt(crs.WktVariant.WKT1_GDAL) if crs.isValid() else ""
    return (crs.authid() or wkt), wkt
