"""Stage 7: apply a transform to point clouds, rasters and vector layers (registered copies).

Inputs are never written over. Point clouds stream chunk by chunk and keep every attribute,
VLR and EVLR; only x, y change (z is left as is: the transform is planimetric). Given the
transform's CRS, a point cloud in another one is moved into it first
(core/rasterize/reproject.py) and written in it.
"""
import copy
import os

import laspy
import numpy as np
from osgeo import gdal, ogr
from shapely import wkb
from shapely.affinity import affine_transform

from .atomic import atomic_path, check_not_input
from .errors import InputError
from .progress import NO_PROGRESS
from .rasterize.reproject import into_crs, moved_points

gdal.UseExceptions()
ogr.UseExceptions()


def open_las(src):
    """laspy's reader of a LAS/LAZ file; InputError naming it when it cannot be read."""
    try:
        return laspy.open(os.fspath(src))
    except (laspy.LaspyException, OSError, ValueError) as exc:
        raise InputError(f"point cloud {src} cannot be read ({exc})") from None


def apply_to_las(src, dst, transform, chunk_size=1_000_000, progress=NO_PROGRESS, crs=None):
    """Write a registered copy of a LAS/LAZ file; returns the number of points written.
    `crs`: the transform's; a file in another CRS is moved into it, then transformed."""
    check_not_input(dst, [src])
    with open_las(src) as reader:
        reprojection = into_crs(src, reader.header, crs) if crs else None
    if reprojection is not None and not reprojection.identity:
        return _apply_reprojected(src, dst, transform, reprojection, chunk_size, progress)
    with open_las(src) as reader, atomic_path(dst) as tmp:
        header = copy.deepcopy(reader.header)
        ox, oy = transform.apply(header.offsets[0], header.offsets[1])
        header.offsets = np.array([round(float(ox), 3), round(float(oy), 3), header.offsets[2]])
        total, done = max(reader.header.point_count, 1), 0
        with laspy.open(tmp, mode="w", header=header,
                        do_compress=str(dst).lower().endswith(".laz")) as writer:
            for points in reader.chunk_iterator(chunk_size):
                x, y = transform.apply(points.x, points.y)
                points.change_scaling(scales=header.scales, offsets=header.offsets)
                points.x, points.y = x, y
                writer.write_points(points)
                done += len(points)
                progress.step(done / total)
    return done


def _apply_reprojected(src, dst, transform, reprojection, chunk_size, progress):
    """apply_to_las for a file in another CRS than the transform's: written in the
    transform's CRS, with offsets and scales of its own."""
    with open_las(src) as reader, atomic_path(dst) as tmp:
        total, done = max(reader.header.point_count, 1), 0
        with laspy.open(tmp, mode="w", header=reprojection.header_for(reader.header),
                        do_compress=str(dst).lower().endswith(".laz")) as writer:
            for points in reader.chunk_iterator(chunk_size):
                x, y = transform.apply(*reprojection.xy(points.x, points.y))
                writer.write_points(moved_points(points, writer.header, x, y))
                done += len(points)
                progress.step(done / total)
    return done


def apply_to_raster(src, dst, transform):
    """A copy of the raster whose geotransform carries the affine: no resampling at all."""
    check_not_input(dst, [src])
    a, b, c, d, e, f = (transform.a, transform.b, transform.c, transform.d, transform.e,
                        transform.f)
    with atomic_path(dst) as tmp:
        ds = gdal.Translate(tmp, os.fspath(src), format="GTiff",
                            creationOptions=["TILED=YES", "COMPRESS=DEFLATE"])
        g = ds.GetGeoTransform()
        ds.SetGeoTransform((a * g[0] + b * g[3] + e, a * g[1] + b * g[4], a * g[2] + b * g[5],
                            c * g[0] + d * g[3] + f, c * g[1] + d * g[4], c * g[2] + d * g[5]))
        ds.FlushCache()
        ds = None


def apply_to_vector(src, dst, transform):
    """A GeoPackage copy of every layer of a vector file with geometries transformed."""
    check_not_input(dst, [src])
    matrix = [transform.a, transform.b, transform.c, transform.d, transform.e, transform.f]
    with atomic_path(dst) as tmp:
        gdal.VectorTranslate(tmp, os.fspath(src), format="GPKG")
        ds = ogr.Open(tmp, 1)
        for i in range(ds.GetLayerCount()):
            layer = ds.GetLayer(i)
            layer.StartTransaction()
            for feat in layer:
                geom = feat.GetGeometryRef()
                if geom is None:
                    continue
                moved = affine_transform(wkb.loads(bytes(geom.ExportToWkb())), matrix)
                feat.SetGeometry(ogr.CreateGeometryFromWkb(moved.wkb))
                layer.SetFeature(feat)
            layer.CommitTransaction()
        ds = None


def pdal_matrix(transform):
    """The transform as PDAL filters.transformation's 4×4 row-major matrix string."""
    t = transform
    return " ".join(f"{v:.12g}" for v in (t.a, t.b, 0, t.e, t.c, t.d, 0, t.f, 0, 0, 1, 0,
                                          0, 0, 0, 1))


POINT_CLOUD_EXT = (".las", ".laz")
RASTER_EXT = (".tif", ".tiff", ".vrt", ".img", ".jp2")
VECTOR_EXT = (".gpkg", ".shp", ".geojson", ".json", ".fgb")


def registered_name(path, folder, suffix):
    """Output path for an input: same name plus suffix, in `folder` (vectors become .gpkg)."""
    base, ext = os.path.splitext(os.path.basename(path))
    ext = ".gpkg" if ext.lower() in VECTOR_EXT else (".tif" if ext.lower() in RASTER_EXT
                                                     else ext)
    return os.path.join(folder, base + suffix + ext)


def apply_to_files(paths, transform, folder, suffix="_registered", progress=NO_PROGRESS,
                   crs=None):
    """Registered copies of point clouds, rasters and vector files (by extension); `crs` is
    the transform's (point clouds in another CRS are moved into it)."""
    os.makedirs(folder, exist_ok=True)
    outputs = []
    for i, path in enumerate(paths):
        out = registered_name(path, folder, suffix)
        check_not_input(out, paths)
        ext = os.path.splitext(path)[1].lower()
        if ext in POINT_CLOUD_EXT:
            apply_to_las(path, out, transform, crs=crs,
                         progress=progress.sub(i / len(paths), (i + 1) / len(paths)))
        elif ext in RASTER_EXT:
            apply_to_raster(path, out, transform)
        elif ext in VECTOR_EXT:
            apply_to_vector(path, out, transform)
        else:
            raise InputError(f"{path}: unknown kind of file {ext!r}; give LAS/LAZ "
                             f"({', '.join(POINT_CLOUD_EXT)}), a raster ({', '.join(RASTER_EXT)})"
                             f" or a vector file ({', '.join(VECTOR_EXT)})")
        outputs.append(out)
        progress.step((i + 1) / len(paths))
    return outputs
