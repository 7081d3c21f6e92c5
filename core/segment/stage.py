"""Stage 2: a raster (ortho or LiDAR intensity) → semantic raster + marking polygons.

The raster is processed window by window: each window is read with a halo of context, the
segmenter labels it, and only the window's core is written, so memory stays bounded whatever
the raster's size and a marking across a window edge is seen whole by both windows. The
pieces of a marking that two cores share are joined again in the polygon layer.
"""
import time
from collections import Counter

import numpy as np
from osgeo import gdal

from .. import threads
from ..atomic import check_not_input
from ..classes import BY_ID, CLASSES
from ..errors import InputError
from ..progress import NO_PROGRESS
from ..raster_io import RasterWriter
from ..vector_io import write_layer
from .classical import ClassicalSegmenter
from .polygons import FIELDS, PolygonCollector
from .source import open_source
from .windows import core_windows

METHODS = ("classical", "onnx", "learned")
LAYER = "markings"


def segment_markings(raster_path, semantic_out, polygons_out=None, *, method="classical",
                     sensor="auto", model=None, class_map=None, conf=0.25, iou=0.5, tile=None,
                     overlap=None, progress=NO_PROGRESS):
    """Segment road markings of `raster_path` into the plugin's class table.

    semantic_out: GeoTIFF, uint8 class id per pixel (0 = background), the input's grid,
        with a colour table. polygons_out (optional): GeoPackage layer 'markings' with
        class_id, class_name, score (0..1) and area (map units²), in the input's CRS.
    method: 'classical' (no model; see core.segment.classical), 'learned' (the shipped
        network, core.segment.learned; `model` may name another file of its kind) or 'onnx'
        (a YOLOv8/YOLO11-seg export given by `model`; `class_map` JSON maps its labels;
        `conf` and `iou` are its detection and NMS thresholds).
    sensor: 'ortho', 'intensity' or 'auto' (three bands or more: ortho).
    tile, overlap: edge of the windows read and the pixels two neighbours share. Defaults:
        the model's input size and a quarter of it (onnx); a 2048 px core with 8 m of
        context each side (classical); 1024 px of the network's cell with 6 m (learned).
    Returns a summary dict (sensor, method, markings, by_class, pixels_by_class, windows,
    seconds).
    """
    if method not in METHODS:
        raise InputError(f"method {method!r} is not one of {', '.join(METHODS)}")
    check_not_input(semantic_out, [raster_path])
    if polygons_out:
        check_not_input(polygons_out, [raster_path, semantic_out])
    start = time.perf_counter()
    source = open_source(raster_path, sensor)
    segmenter = _segmenter(method, source, model, class_map, conf, iou)
    core, halo = _window_sizes(method, segmenter, tile, overlap)
    grid = source.grid
    windows = list(core_windows(grid, core, halo))
    collector = PolygonCollector(grid)
    pixels = np.zeros(256, np.int64)
    # the classical rules on two windows at once (OpenCV and numpy release the GIL); a
    # model runs on onnxruntime's own threads
    sources = threads.PerThread(lambda: open_source(raster_path, sensor))
    labelled = threads.in_order(lambda w: segmenter(*sources.get().read(*w.read)), windows,
                                threads.THREADS if method == "classical" else 1,
                                "semreg-segment")
    with RasterWriter(semantic_out, grid, color_table=color_table()) as out:
        out.ds.GetRasterBand(1).SetCategoryNames(["background"] + [c.label for c in CLASSES])
        for i, (window, (classes, instances, table)) in enumerate(zip(windows, labelled)):
            progress.step(0.95 * (i + 1) / len(windows))
            rows, cols = window.core_in_read
            out.write(classes[rows, cols], window.core[0], window.core[1])
            pixels += np.bincount(classes[rows, cols].ravel(), minlength=256)
            if polygons_out:
                collector.add(window, instances[rows, cols], table)
        features = list(collector.features()) if polygons_out else []
        if polygons_out:
            write_layer(polygons_out, LAYER, "Polygon", FIELDS, features, grid.crs_wkt)
    progress.set(1.0)
    counts = Counter(BY_ID[f[1]["class_id"]].name for f in features)
    return {"sensor": source.sensor, "method": method, "markings": len(features),
            "by_class": dict(sorted(counts.items())),
            "pixels_by_class": {c.name: int(pixels[c.id]) for c in CLASSES if pixels[c.id]},
            "windows": len(windows), "seconds": round(time.perf_counter() - start, 2)}


def color_table():
    """GDAL colour table of the class ids (0 transparent)."""
    table = gdal.ColorTable()
    table.SetColorEntry(0, (0, 0, 0, 0))
    for c in CLASSES:
        table.SetColorEntry(c.id, (*c.color, 255))
    return table


def _segmenter(method, source, model, class_map, conf, iou):
    cell = (source.grid.dx, source.grid.dy)
    if method == "classical":
        return ClassicalSegmenter(cell, source.sensor, source.max_filter)
    if method == "learned":
        from .learned import LearnedSegmenter
        return LearnedSegmenter(source, model)
    if not model:
        raise InputError("the onnx method needs a model file (a YOLOv8/YOLO11-seg ONNX export)")
    from .onnx_segmenter import OnnxSegmenter
    return OnnxSegmenter(model, class_map, source, conf=conf, iou=iou)


def _window_sizes(method, segmenter, tile, overlap):
    """(core, halo) in pixels from the user's tile and overlap (None: defaults)."""
    if method == "onnx":
        tile = tile or segmenter.imgsz
        segmenter.canvas_size(tile)      # refuses a tile the model cannot take
        overlap = tile // 4 if overlap is None else overlap
    else:
        overlap = 2 * segmenter.halo if overlap is None else overlap
        tile = tile or segmenter.core + overlap
    if overlap < 0 or tile - overlap < 16:
        raise InputError(f"tile {tile} px with overlap {overlap} px leaves no core; the "
                         f"overlap must be at least 16 px smaller than the tile")
    return tile - overlap, overlap // 2
