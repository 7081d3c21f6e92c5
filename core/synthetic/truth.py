"""A generated scene's true markings burnt onto a raster grid, as either sensor sees them.

Shared by the segmentation bench (IoU) and the segmenter's training tiles, so both count the
same truth: the ortho's markings where the ortho shows the ground, the point cloud's moved by
the scene's misalignment into its own coordinates.
"""
import json
import os

from shapely import affinity, wkb

from ..geom_raster import burn
from ..vector_io import read_layer

UNCLASSED = 255            # truth value of paint that has no class (teeth, stall lines, hatching)


def scene_layout(scene):
    """The layout of a scene.json document, rebuilt from its parameters (style included)."""
    from .layout import DEPTH, make_layout
    from .scene import SceneParams

    p = {k: tuple(v) if isinstance(v, list) else v for k, v in scene["params"].items()}
    params = SceneParams(**p)
    return make_layout(params.seed, params.length, params.origin, style=params.style(),
                       depth=params.width or DEPTH)


def truth_raster(folder, grid, sensor):
    """(truth class raster on `grid`, hidden ground mask or None, layout, scene document).

    Class ids as core.classes, UNCLASSED for paint of no class; `hidden` (ortho only) is
    the ground under roofs, cars, crowns and poles."""
    from .ortho import covered_area

    with open(os.path.join(folder, "scene.json"), encoding="utf-8") as fh:
        scene = json.load(fh)
    layout = scene_layout(scene)
    rows, _ = read_layer(os.path.join(folder, "markings_truth.gpkg"))
    items = [(wkb.loads(g), a["class_id"]) for g, a in rows]
    other = os.path.join(folder, "other_paint.gpkg")
    unclassed = [(wkb.loads(g), UNCLASSED) for g, _ in read_layer(other)[0]] \
        if os.path.exists(other) else []
    if sensor == "intensity":
        coeffs = misalignment_coeffs(scene)
        items = [(affinity.affine_transform(g, coeffs), c) for g, c in items]
        unclassed = [(affinity.affine_transform(g, coeffs), c) for g, c in unclassed]
        hidden = None
    else:
        hidden = burn(grid, [(covered_area(layout, scene["params"]["seed"]), 1)]) > 0
    truth = burn(grid, items)
    if unclassed:
        truth[(burn(grid, unclassed) > 0) & (truth == 0)] = UNCLASSED
    return truth, hidden, layout, scene


def misalignment_coeffs(scene):
    """The scene's misalignment as shapely's affine_transform coefficients."""
    m = scene["misalignment"]
    return [m["a"], m["b"], m["c"], m["d"], m["e"], m["f"]]
