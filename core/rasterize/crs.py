"""CRS helpers for point clouds: the horizontal part of a CRS, and equivalence in practice.

Two WKTs can name the same CRS differently (one writer spells the ellipsoid out, another
loses it and falls back to WGS84's, which is 0.1 mm from GRS80's). Stages compare CRSs by
where they put points, not by their text.
"""
from osgeo import osr


def horizontal_wkt(wkt):
    """WKT of the horizontal part of a CRS (a compound CRS loses its vertical part)."""
    srs = osr.SpatialReference()
    srs.ImportFromWkt(wkt)
    if srs.IsCompound():
        srs.StripVertical()
    return srs.ExportToWkt()


def equivalent(wkt_a, wkt_b, bounds, tolerance):
    """True when both CRSs put the corners of `bounds` within `tolerance` map units."""
    a, b = _srs(wkt_a), _srs(wkt_b)
    if a.IsSame(b):
        return True
    try:
        to_b = osr.CoordinateTransformation(a, b)
        xmin, ymin, xmax, ymax = bounds
        for x, y in ((xmin, ymin), (xmin, ymax), (xmax, ymin), (xmax, ymax)):
            bx, by, _ = to_b.TransformPoint(x, y)
            if abs(bx - x) > tolerance or abs(by - y) > tolerance:
                return False
    except RuntimeError:  # no transformation between them: certainly not the same
        return False
    return True


def _srs(wkt):
    srs = osr.SpatialReference()
    srs.ImportFromWkt(wkt)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)  # x = easting, as in the data
    return srs
