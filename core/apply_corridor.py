"""Apply a corridor correction (core/corridor/correction.py) to point clouds, point by point.

Each point is corrected by the correction at its own GPS time (or its distance along the
corridor's path line), so the correction is continuous across segment joins and across chunk
and tile edges alike. Streamed chunk by chunk; every attribute and VLR is kept; inputs are
never written over. Only point clouds carry a time per point: rasters and vector files are
refused with the reason.

The correction is in the ortho's CRS. A file in another CRS has its points moved into that
CRS first (core/rasterize/reproject.py), then corrected, and is written in the correction's
CRS; a file that names no CRS is taken to be in it already.
"""
import os

import laspy

from .apply import POINT_CLOUD_EXT, open_las, registered_name
from .atomic import atomic_path, check_not_input
from .errors import InputError
from .progress import NO_PROGRESS
from .rasterize.reproject import into_crs, moved_points


def apply_corridor_to_las(src, dst, corridor, chunk_size=1_000_000, progress=NO_PROGRESS):
    """Write a corrected copy of a LAS/LAZ file; returns the number of points written."""
    check_not_input(dst, [src])
    with open_las(src) as reader, atomic_path(dst) as tmp:
        if corridor.parameter == "gps_time" and \
                "gps_time" not in reader.header.point_format.dimension_names:
            raise InputError(f"point cloud {src} has no GPS time, and the corridor correction "
                             "varies with GPS time; give the drive's own tiles (point formats "
                             "1, 3, 5–10 carry it)")
        reprojection = into_crs(src, reader.header, corridor.crs)
        total, done = max(reader.header.point_count, 1), 0
        with laspy.open(tmp, mode="w", header=reprojection.header_for(reader.header),
                        do_compress=str(dst).lower().endswith(".laz")) as writer:
            for points in reader.chunk_iterator(chunk_size):
                x, y = reprojection.xy(points.x, points.y)
                t = corridor.parameter_of(x, y, points.gps_time if corridor.parameter ==
                                          "gps_time" else None)
                cx, cy = corridor.apply(x, y, t)
                if reprojection.identity:
                    points.x, points.y = cx, cy
                else:
                    points = moved_points(points, writer.header, cx, cy)
                writer.write_points(points)
                done += len(points)
                progress.step(done / total)
    return done


def apply_corridor_to_files(paths, corridor, folder, suffix="_registered", progress=NO_PROGRESS):
    """Corrected copies of LAS/LAZ files in `folder`; returns their paths."""
    os.makedirs(folder, exist_ok=True)
    outputs = []
    for i, path in enumerate(paths):
        if os.path.splitext(path)[1].lower() not in POINT_CLOUD_EXT:
            raise InputError(f"{path}: a corridor correction varies along the drive, point by "
                             "point; it applies to the drive's LAS/LAZ files only (register a "
                             "raster or vector file with a single transform)")
        out = registered_name(path, folder, suffix)
        check_not_input(out, paths)
        apply_corridor_to_las(path, out, corridor,
                              progress=progress.sub(i / len(paths), (i + 1) / len(paths)))
        outputs.append(out)
    return outputs
