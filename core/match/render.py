"""What the matcher sees of one raster in a view: an 8-bit grey image, and the classes.

Semantic images are drawn the same way for both sensors, so one marking looks the same in
both: background black, each class its own fixed grey level, edges softened by a one-pixel
blur (at the common cell, so the two sides stay alike whatever their own resolution).
Paint images (the refinement's) draw every class alike: the two sensors may class one marking
differently, and its outline is what aligns. Original rasters: RGB → luminance; one band
(intensity) → 2–98 % stretch over the whole raster; nodata → black.
"""
import cv2
import numpy as np

from ..classes import CLASSES

SEMANTIC_BLUR = 1.0         # px at the common cell
MARKING_GREY = 255.0        # class ids outside the table (e.g. a 0/255 mask)
CLASS_REACH = 6.0           # common cells from a keypoint to the marking it belongs to:
                            # learned detectors put corners a few cells outside the paint


def _class_levels():
    """Grey level per class id: spread over 150..255, neighbouring ids far apart."""
    lut = np.full(256, MARKING_GREY, np.float32)
    lut[0] = 0.0
    n = len(CLASSES)
    for rank, c in enumerate(sorted(CLASSES, key=lambda c: (c.id * 5) % n)):
        lut[c.id] = 150.0 + 105.0 * rank / (n - 1)
    return lut


CLASS_GREY = _class_levels()
PAINT_GREY = np.where(np.arange(256) > 0, MARKING_GREY, 0.0).astype(np.float32)


class ClassBox:
    """Class ids on a box grid, looked up at map points.

    Keypoints sit on marking edges and corners, often just outside the marked cells, so a
    point takes the class of the nearest marked cell within `reach` (map units); 0 beyond.
    """

    def __init__(self, classes, grid, reach=0.0):
        self.classes, self.grid = classes, grid
        self.reach = reach / min(grid.dx, grid.dy) if grid else 0.0
        self._nearest = None

    def _distances(self):
        """(distance to, class of) the nearest marked cell, per cell; made on first use (the
        refinement renders thousands of windows and never looks classes up)."""
        if self._nearest is None:
            background = (self.classes == 0).astype(np.uint8)
            # labels number the zero cells of `background` in scan order
            distance, labels = cv2.distanceTransformWithLabels(
                background, cv2.DIST_L2, 3, labelType=cv2.DIST_LABEL_PIXEL)
            marked = np.concatenate([[0], self.classes[background == 0]])
            self._nearest = distance, marked[labels]
        return self._nearest

    def at(self, xy):
        out = np.zeros(len(xy), int)
        if self.grid is None:
            return out
        distance, nearest = self._distances()
        col, row = self.grid.to_pixel(xy[:, 0], xy[:, 1])
        col, row = np.floor(col).astype(int), np.floor(row).astype(int)
        h, w = self.classes.shape
        inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        r, c = row[inside], col[inside]
        out[inside] = np.where(distance[r, c] <= self.reach, nearest[r, c], 0)
        return out


NO_CLASSES = ClassBox(None, None)


class Side:
    """One sensor's raster and (optional) semantic raster, rendered into views."""

    def __init__(self, image, semantic, match_on, cell, crisp=False):
        """crisp: semantic images are taken nearest-neighbour (match_features sets it when
        both semantic rasters are at the common cell). The reference's windows lie on its
        own pixels and the target's are seen through the alignment: bilinear resampling
        would soften the target's edges only (bench_match seed 1: 482 matches, 670 with
        nearest). Where one side is resampled to a coarser cell, both stay bilinear."""
        self.image, self.semantic, self.match_on, self.cell = image, semantic, match_on, cell
        self.crisp = crisp and match_on == "semantic"
        self.stretch = None
        if match_on == "original" and not (image.is_byte and len(image.bands) == 3):
            self.stretch = image.stretch_limits()

    def render(self, view):
        """(uint8 image of the view, ClassBox for the class lookup at keypoints)."""
        bounds = view.footprint(margin=2 * self.cell)
        classes = self._classes(bounds)
        if self.match_on in ("semantic", "paint"):
            if classes is NO_CLASSES:
                grey = np.zeros((view.grid.height, view.grid.width), np.float32)
            else:
                levels = CLASS_GREY if self.match_on == "semantic" else PAINT_GREY
                grey = self._resample(levels[classes.classes], classes.grid, view,
                                      cv2.INTER_NEAREST if self.crisp else cv2.INTER_LINEAR)
                grey = cv2.GaussianBlur(grey, (0, 0), SEMANTIC_BLUR)
        else:
            grey = self._original(bounds, view)
        return np.clip(grey + 0.5, 0, 255).astype(np.uint8), classes

    def content_share(self, bounds, samples=256):
        """Share of a window's cells holding markings (matching on semantic images) or data
        (on the original rasters, which hold features where no marking was found),
        from a sparse nearest-neighbour sample: cheap enough to rank every window."""
        marked = self.match_on == "semantic"
        source = self.semantic if marked else self.image
        cell = max(bounds[2] - bounds[0], bounds[3] - bounds[1]) / samples
        got = source.read(bounds, cell, "nearest")
        if got is None:
            return 0.0
        array = got[0] if got[0].ndim == 2 else got[0][0]
        if marked:
            return float(np.mean(array > 0))
        return float(np.mean(source.valid(array)))

    def _classes(self, bounds):
        if self.semantic is None:
            return NO_CLASSES
        got = self.semantic.read(bounds, self.cell, "mode")
        if got is None:
            return NO_CLASSES
        array, box = got
        ids = np.where(self.semantic.valid(array), np.clip(array, 0, 255), 0).astype(np.uint8)
        return ClassBox(ids, box, CLASS_REACH * self.cell)

    def _original(self, bounds, view):
        got = self.image.read(bounds, self.cell, "average")
        if got is None:
            return np.zeros((view.grid.height, view.grid.width), np.float32)
        array, box = got
        valid = self.image.valid(array)
        if array.ndim == 3:
            grey = (0.299 * array[0] + 0.587 * array[1] + 0.114 * array[2]).astype(np.float32)
        else:
            grey = array.astype(np.float32)
        if self.stretch is not None:
            lo, hi = self.stretch
            grey = np.clip((grey - lo) * (255.0 / (hi - lo)), 0, 255)
        grey[~valid] = 0.0
        return self._resample(grey, box, view)

    def _resample(self, grey, box, view, interpolation=cv2.INTER_LINEAR):
        """Warp a float image on `box` into the view, low-pass filtered first when the box is
        finer than the common cell (no aliasing)."""
        ratio = self.cell / min(box.dx, box.dy)
        if ratio > 1.05:
            grey = cv2.GaussianBlur(grey, (0, 0), 0.5 * np.sqrt(ratio * ratio - 1.0))
        return view.warp(np.ascontiguousarray(grey, np.float32), box, interpolation)
