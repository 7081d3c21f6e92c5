"""Stage 2: road-marking segmentation (classical or ONNX) and training-data export."""
from .source import SENSORS
from .stage import METHODS, segment_markings
from .training import export_training_tiles

__all__ = ["METHODS", "SENSORS", "segment_markings", "export_training_tiles"]
