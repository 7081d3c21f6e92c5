"""Training data for a YOLO-seg model: image tiles, label files and dataset.yaml.

From a raster (ortho, or intensity stretched to 8 bits as the onnx method feeds a model)
and a layer of hand-digitised marking polygons whose class field holds a class name of the
plugin or its id. Class index = plugin class id − 1, so a model trained on it needs no class
map. The folder is written under a temporary name and renamed when complete.
"""
import os

import cv2
import numpy as np
import shapely
from shapely.geometry import box as shapely_box

from ..atomic import atomic_path
from ..classes import BY_ID, BY_NAME, CLASSES
from ..errors import CrsError, InputError
from ..progress import NO_PROGRESS
from ..raster_io import same_crs
from ..vector_io import read_layer
from .source import byte_stretch, open_source, to_rgb8
from .yolo_labels import label_lines

IMAGE_FORMATS = ("png", "jpg")
JPEG_QUALITY = 95


def export_training_tiles(raster, polygons_path, class_field, out_dir, tile=640, overlap=64,
                          split=0.2, seed=0, image_format="png", layer=None,
                          progress=NO_PROGRESS):
    """Write images/{train,val}, labels/{train,val} and dataset.yaml into `out_dir`.

    Tiles of `tile` px (edge tiles padded black) overlap by `overlap` px; tiles without any
    valid pixel are skipped; a share `split` of the rest, drawn with `seed`, goes to val.
    Returns {tiles, train, val, labels, dataset}.
    """
    if image_format not in IMAGE_FORMATS:
        raise InputError(f"image format {image_format!r} is not one of {IMAGE_FORMATS}")
    if not 0 <= overlap < tile:
        raise InputError(f"overlap {overlap} px must be at least 0 and less than the tile "
                         f"({tile} px)")
    if not 0.0 <= split <= 1.0:
        raise InputError(f"validation share {split} must lie between 0 and 1")
    source = open_source(raster)
    items = _markings(polygons_path, layer, class_field, source.grid.crs_wkt)
    tree = shapely.STRtree([g for g, _ in items]) if items else None
    out_dir = os.path.abspath(out_dir)
    _check_folder(out_dir)
    stretch = byte_stretch(source)
    rng = np.random.default_rng(seed)
    windows = list(source.grid.windows(tile, overlap))
    stem = os.path.splitext(os.path.basename(raster))[0]
    counts = {"tiles": 0, "train": 0, "val": 0, "labels": 0}
    with atomic_path(out_dir) as tmp:
        for part in ("images/train", "images/val", "labels/train", "labels/val"):
            os.makedirs(os.path.join(tmp, part))
        for i, (col0, row0, cols, rows) in enumerate(windows):
            progress.step(i / len(windows))
            planes, valid = source.read(col0, row0, cols, rows)
            if not valid.any():
                continue
            subset = "val" if rng.random() < split else "train"
            name = f"{stem}_r{row0:06d}_c{col0:06d}"
            image = np.zeros((tile, tile, 3), np.uint8)
            image[:rows, :cols] = to_rgb8(planes, valid, stretch)
            _write_image(os.path.join(tmp, "images", subset, f"{name}.{image_format}"), image)
            grid = source.grid.window(col0, row0, tile, tile)
            near = [items[k] for k in tree.query(shapely_box(*grid.bounds))] if tree else []
            lines = label_lines(near, grid, tile)
            with open(os.path.join(tmp, "labels", subset, f"{name}.txt"), "w") as fh:
                fh.write("".join(line + "\n" for line in lines))
            counts["tiles"] += 1
            counts[subset] += 1
            counts["labels"] += len(lines)
        _write_yaml(os.path.join(tmp, "dataset.yaml"), out_dir)
    progress.set(1.0)
    return {**counts, "dataset": os.path.join(out_dir, "dataset.yaml")}


def _markings(path, layer, field, raster_wkt):
    """(geometry, class index) of every polygon, class index = plugin class id − 1."""
    rows, wkt = read_layer(path, layer)
    if wkt and raster_wkt and not same_crs(wkt, raster_wkt):
        raise CrsError(f"polygons {path} are not in the raster's CRS; reproject them first")
    items = []
    for geom_wkb, attrs in rows:
        if field not in attrs:
            raise InputError(f"polygons {path} have no field {field!r} "
                             f"(fields: {', '.join(attrs)})")
        if geom_wkb is None:
            continue
        geom = shapely.from_wkb(geom_wkb)
        if not geom.is_valid:
            geom = shapely.make_valid(geom)
        items.append((geom, _class_id(path, attrs[field]) - 1))
    return items


def _class_id(path, value):
    """A class id from a class name or id (int or numeric text)."""
    text = str(value).strip() if value is not None else ""
    if text in BY_NAME:
        return BY_NAME[text].id
    if text.isdigit() and int(text) in BY_ID:
        return int(text)
    try:
        number = float(text)
    except ValueError:
        number = None
    if number is not None and number.is_integer() and int(number) in BY_ID:
        return int(number)
    raise InputError(f"polygons {path}: class {value!r} is neither a class name of the plugin "
                     f"({', '.join(BY_NAME)}) nor an id 1–{len(CLASSES)}")


def _check_folder(out_dir):
    if os.path.isdir(out_dir):
        if os.listdir(out_dir):
            raise InputError(f"output folder {out_dir} is not empty; choose a new folder")
        os.rmdir(out_dir)   # replaced by the complete folder at the end
    elif os.path.exists(out_dir):
        raise InputError(f"output folder {out_dir} is a file; choose a folder")


def _write_image(path, rgb):
    params = [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY] if path.endswith(".jpg") else []
    if not cv2.imwrite(path, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), params):
        raise InputError(f"image {path} could not be written")


def _write_yaml(path, root):
    names = "".join(f"  {c.id - 1}: {c.name}\n" for c in CLASSES)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("# YOLO segmentation dataset (semantic_registration, exporttrainingtiles)\n"
                 f"path: {root}\ntrain: images/train\nval: images/val\nnames:\n{names}")
