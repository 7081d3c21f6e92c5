"""Marking polygons from the per-window instance rasters, joined across window seams.

Each window polygonises the instances of its core (GDAL, exact pixel edges). A marking that
crosses a seam comes out of two windows as two pieces of the same class that touch along
the seam; they are merged by union before the layer is written.
"""
import numpy as np
import shapely
from osgeo import gdal, ogr
from shapely.ops import unary_union

from ..classes import BY_ID

FIELDS = [("class_id", int), ("class_name", str), ("score", float), ("area", float)]
SIMPLIFY = 0.5         # pixels: removes the staircase of pixel edges, keeps the shape


class PolygonCollector:
    """Gathers window pieces; `features()` merges them and yields the layer's features."""

    def __init__(self, grid):
        self.grid = grid
        self.pieces = []     # (class id, score, geometry, touches a seam)

    def add(self, window, instances, table):
        """Polygonise a window's core (`instances`: int32 ids of `table` {id: (class, score)})."""
        if not table:
            return
        col0, row0, cols, rows = window.core
        core = self.grid.window(col0, row0, cols, rows)
        for iid, geom in _polygonize(instances, core).items():
            cid, score = table[iid]
            self.pieces.append((cid, score, geom, _on_seam(geom, core, self.grid)))

    def features(self):
        """(geometry, attributes) of every marking, seams healed."""
        tol = SIMPLIFY * min(self.grid.dx, self.grid.dy)
        for cid, score, geom in _merge_across_seams(self.pieces, tol):
            geom = _polygonal(geom.simplify(tol, preserve_topology=False))
            if geom.is_empty:
                continue
            yield geom, {"class_id": cid, "class_name": BY_ID[cid].name,
                         "score": round(float(score), 3), "area": round(geom.area, 4)}


def _polygonize(instances, grid):
    """{instance id: geometry} of an int32 instance array on `grid` (0 = none)."""
    rows, cols = instances.shape
    ds = gdal.GetDriverByName("MEM").Create("", cols, rows, 1, gdal.GDT_Int32)
    ds.SetGeoTransform(grid.geotransform)
    band = ds.GetRasterBand(1)
    band.WriteArray(instances.astype(np.int32))
    mem = ogr.GetDriverByName("Memory").CreateDataSource("")
    layer = mem.CreateLayer("p", None, ogr.wkbPolygon)
    layer.CreateField(ogr.FieldDefn("id", ogr.OFTInteger))
    gdal.Polygonize(band, band, layer, 0, [])
    parts = {}
    for feat in layer:
        parts.setdefault(feat.GetField(0), []).append(
            shapely.from_wkb(bytes(feat.GetGeometryRef().ExportToWkb())))
    # the regions of one value are disjoint (4-connected): together they are a MultiPolygon
    return {iid: p[0] if len(p) == 1 else shapely.MultiPolygon(p) for iid, p in parts.items()}


def _polygonal(geom):
    """A valid (multi)polygon: simplification may leave a self-touching ring behind."""
    if geom.is_valid:
        return geom
    fixed = shapely.make_valid(geom)
    return shapely.union_all([g for g in getattr(fixed, "geoms", [fixed])
                              if g.geom_type in ("Polygon", "MultiPolygon")])


def _on_seam(geom, core, grid):
    """True if the piece reaches an edge of its core that is not the raster's edge."""
    x0, y0, x1, y1 = geom.bounds
    cx0, cy0, cx1, cy1 = core.bounds
    gx0, gy0, gx1, gy1 = grid.bounds
    eps = 1e-3 * min(grid.dx, grid.dy)
    return ((x0 <= cx0 + eps and cx0 > gx0 + eps) or (x1 >= cx1 - eps and cx1 < gx1 - eps)
            or (y0 <= cy0 + eps and cy0 > gy0 + eps) or (y1 >= cy1 - eps and cy1 < gy1 - eps))


def _merge_across_seams(pieces, tol):
    """(class, area-weighted score, geometry) with touching same-class seam pieces united."""
    seam = [i for i, p in enumerate(pieces) if p[3]]
    parent = {i: i for i in seam}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if seam:
        tree = shapely.STRtree([pieces[i][2] for i in seam])
        for i in seam:
            x0, y0, x1, y1 = pieces[i][2].bounds
            for m in tree.query(shapely.box(x0 - tol, y0 - tol, x1 + tol, y1 + tol)):
                j = seam[int(m)]
                if j != i and pieces[j][0] == pieces[i][0] and \
                        shapely.dwithin(pieces[j][2], pieces[i][2], tol):
                    parent[root(i)] = root(j)
    groups = {}
    for i in range(len(pieces)):
        groups.setdefault(root(i) if i in parent else i, []).append(pieces[i])
    for members in groups.values():
        areas = np.array([m[2].area for m in members])
        score = float(np.average([m[1] for m in members], weights=areas + 1e-12))
        geom = members[0][2] if len(members) == 1 else unary_union([m[2] for m in members])
        yield members[0][0], score, geom
