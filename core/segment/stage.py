"""Stage 2 entry point (being written)."""
from ..progress import NO_PROGRESS

METHODS = ("classical", "onnx")
SENSORS = ("auto", "ortho", "intensity")


def segment_markings(raster_path, semantic_out, polygons_out=None, *, method="classical",
                     sensor="auto", model=None, class_map=None, conf=0.25, iou=0.5, tile=None,
                     overlap=None, progress=NO_PROGRESS):
    raise NotImplementedError
