"""Stage 1: point cloud(s) → ground intensity raster (`semreg:rasterizepointcloud`)."""
from .stage import rasterize_pointcloud

__all__ = ["rasterize_pointcloud"]
