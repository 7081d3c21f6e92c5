"""Stage 1: point cloud(s) → ground intensity raster (`semreg:rasterizepointcloud`).

The stage is imported on first use: a reading worker process (reading.py) and the modules that
only reproject points need none of the gridding's OpenCV and scipy.
"""
__all__ = ["rasterize_pointcloud"]


def __getattr__(name):
    if name == "rasterize_pointcloud":
        from .stage import rasterize_pointcloud
        return rasterize_pointcloud
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
