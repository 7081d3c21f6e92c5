"""Stage 3: keypoint matching of the target (point-cloud) raster to the reference (ortho)."""
from .methods import METHODS
from .stage import MATCH_ON, match_features

__all__ = ["METHODS", "MATCH_ON", "match_features"]
