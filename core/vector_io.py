"""GeoPackage layers through OGR: write features atomically, read them back as dicts."""
import os

from osgeo import ogr, osr

from .atomic import atomic_path
from .errors import InputError

ogr.UseExceptions()

_OGR_TYPES = {int: ogr.OFTInteger64, float: ogr.OFTReal, str: ogr.OFTString, bool: ogr.OFTInteger}
_GEOM_TYPES = {"Point": ogr.wkbPoint, "LineString": ogr.wkbLineString,
               "Polygon": ogr.wkbMultiPolygon, "MultiPolygon": ogr.wkbMultiPolygon}


def write_layer(path, layer_name, geom_type, fields, features, crs_wkt=""):
    """Write one layer of a new GeoPackage at `path`, atomically.

    fields: [(name, python type)]; features: iterable of (shapely geometry, {field: value}).
    Polygons are stored as MultiPolygon so one layer holds both kinds.
    """
    with atomic_path(path) as tmp:
        ds = ogr.GetDriverByName("GPKG").CreateDataSource(tmp)
        srs = None
        if crs_wkt:
            srs = osr.SpatialReference()
            srs.ImportFromWkt(crs_wkt)
        layer = ds.CreateLayer(layer_name, srs, _GEOM_TYPES[geom_type])
        for name, typ in fields:
            defn = ogr.FieldDefn(name, _OGR_TYPES[typ])
            if typ is bool:
                defn.SetSubType(ogr.OFSTBoolean)
            layer.CreateField(defn)
        layer.StartTransaction()
        defn = layer.GetLayerDefn()
        for geom, attrs in features:
            feat = ogr.Feature(defn)
            g = ogr.CreateGeometryFromWkb(geom.wkb)
            if geom_type in ("Polygon", "MultiPolygon"):
                g = ogr.ForceToMultiPolygon(g)
            feat.SetGeometry(g)
            for name, value in attrs.items():
                feat.SetField(name, int(value) if isinstance(value, bool) else value)
            layer.CreateFeature(feat)
        layer.CommitTransaction()
        ds = None


def read_layer(path, layer_name=None):
    """Read a vector layer: (list of (wkb bytes, {field: value}), crs wkt)."""
    if not os.path.exists(path):
        raise InputError(f"vector file {path} does not exist")
    try:
        ds = ogr.Open(os.fspath(path))
    except RuntimeError as exc:
        raise InputError(f"vector file {path} cannot be read ({exc})") from None
    layer = ds.GetLayerByName(layer_name) if layer_name else ds.GetLayer(0)
    if layer is None:
        raise InputError(f"vector file {path} has no layer {layer_name!r}")
    srs = layer.GetSpatialRef()
    rows = []
    for feat in layer:
        geom = feat.GetGeometryRef()
        rows.append((bytes(geom.ExportToWkb()) if geom else None, feat.items()))
    return rows, (srs.ExportToWkt() if srs else "")
