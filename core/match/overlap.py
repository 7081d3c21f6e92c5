"""The coarse alignment decided by the whole overlap: every marking of both sensors votes.

Match counts in a few windows let a repeated pattern outvote the rest: a crossing matched one
stripe off still gives many mutually consistent matches. Here the target's semantic raster,
turned over ±max_rotation, is correlated with the reference's over every shift the prior
allows, on all of the overlap at once. Markings are split into groups (symbols, crossings,
lane lines, transverse bars, and all paint together), each normalised on its own, so a large
crossing is one vote among the markings and not most of the score. Two levels: a coarse one
(about 256 cells across) searches every angle and shift; a fine one (about 1024 across, fine
enough to resolve crossing stripes) refines the best few peaks. The best hypothesis is the
alignment; the best one that is *distinct* from it (another angle, or a shift by a pattern's
period) measures how ambiguous the markings are.

A hypothesis is a rotation θ about the centre c of the target's data and a shift t:
H(p) = R(θ)(p − c) + c + t, target map → reference map (scale 1: both rasters are
georeferenced, and a few per mille of scale are left to the matches).
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError, OverlapError, RefusedError
from ..progress import NO_PROGRESS
from ..raster_io import Grid
from ..transform import Affine
from .sources import RasterSource, check_same_crs
from .views import View

# class ids per group: symbols, crossings, lane lines, transverse bars (see core/classes.py)
GROUPS = {"symbols": (1, 2, 3, 4, 13), "crossings": (5, 6), "lines": (7, 8, 11, 12),
          "bars": (9, 10)}
ALL = "all paint"
COARSE_CELLS = 256       # cells across the search box at the coarse level
FINE_CELLS = 1024        # ... and at the fine level
MIN_GROUP_AREA = 0.5     # m² of paint a group needs on both sides to vote
MIN_PAINT_AREA = 2.0     # m² of paint either side needs for any alignment
PEAKS_PER_ANGLE = 3
EDGE_MARGIN = 0.25       # the prior widened by this share when the best reaches its edge
CANDIDATES = 5           # coarse peaks refined at the fine level
FINE_ANGLES = 2          # fine angles each side of a coarse one, a quarter step apart
SAME_CELLS, SAME_M = 4.0, 0.25   # hypotheses closer than this (and 4 fine cells) are one
# an alternative farther than this (and 3 fine cells) is another hypothesis, not the best one's
# broad peak: less than a crossing's period (0.8–1.4 m), more than a weak rotation moves
ALTERNATIVE_CELLS, ALTERNATIVE_M = 3.0, 0.6
POLISH_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-5)


@dataclass(frozen=True)
class Hypothesis:
    angle: float         # degrees, counter-clockwise
    shift: tuple         # (tx, ty) map units
    score: float         # 0..1: mean over the voting groups of their normalised correlation

    def affine(self, centre):
        return Affine.similarity(1.0, self.angle, *self.shift, about=centre)


@dataclass
class Layer:
    """One sensor's marking groups on a grid, blurred by about a cell (float32 each)."""
    grid: Grid
    groups: dict
    coverage: np.ndarray      # float32 0..1: where the sensor has data


@dataclass
class Alignment:
    """What the search found: the best hypothesis, the best distinct one, the candidates."""
    search: "OverlapSearch"
    best: Hypothesis
    alternative: Hypothesis
    candidates: list
    prior: float = None      # the user's largest offset (the search may have looked past it)

    @property
    def transform(self):
        return self.best.affine(self.search.centre)

    def summary(self):
        s = self.search

        def described(h):
            return None if h is None else {"rotation_deg": h.angle, "shift": list(h.shift),
                                           "score": h.score}

        return {"centre": list(s.centre), "coarse_cell": s.coarse_cell,
                "fine_cell": s.fine_cell, "groups": s.voting_groups(),
                "paint_m2": s.areas, "best": described(self.best),
                "alternative": described(self.alternative),
                "candidates": [described(h) for h in self.candidates]}


def align_overlap(reference_semantic, target_semantic, coverage=None, *, max_offset=3.0,
                  max_rotation=30.0, cell=None, progress=NO_PROGRESS):
    """Alignment target → reference decided by all the markings of the overlap.

    coverage: the target's data raster (the intensity raster): its nodata cells are not
    compared. Raises RefusedError when either side has too little paint to align on.
    """
    def searched(offset, progress):
        search = OverlapSearch(reference_semantic, target_semantic, coverage,
                               max_offset=offset, max_rotation=max_rotation, cell=cell)
        search.require_paint()
        return Alignment(search, *search.run(progress), prior=max_offset)

    alignment = searched(max_offset, progress)
    if alignment.search.reaches_edge(alignment.best):
        # the prior may cut off the truth just past its edge, at another angle: look there
        # too, so that the verification can say the point cloud is off by more than the prior
        wider = searched(max_offset * (1 + EDGE_MARGIN), NO_PROGRESS)
        if wider.best.score > alignment.best.score and \
                wider.search.distinct(wider.best, alignment.best):
            return wider
    return alignment


def search_box(centre, half, radius, max_rotation, margin):
    """Where data of half-sizes `half` (x, y) about `centre` can lie on the reference: its
    bounding box turned by up to `max_rotation` degrees (never past the data's `radius`),
    grown by `margin` (the offset the prior allows, and more)."""
    turn = math.radians(min(max_rotation, 90.0))
    half_w, half_h = half
    ext_x = max(half_w, min(radius, half_w * math.cos(turn) + half_h * math.sin(turn)))
    ext_y = max(half_h, min(radius, half_h * math.cos(turn) + half_w * math.sin(turn)))
    return (centre[0] - ext_x - margin, centre[1] - ext_y - margin,
            centre[0] + ext_x + margin, centre[1] + ext_y + margin)


class OverlapSearch:
    """The semantic rasters of both sensors, prepared once; `run` searches, `score` rates
    any transform at the fine level (the verification uses it)."""

    def __init__(self, reference_semantic, target_semantic, coverage=None, *, max_offset=3.0,
                 max_rotation=30.0, cell=None):
        self.ref = RasterSource(reference_semantic, "reference semantic", "classes")
        self.tgt = RasterSource(target_semantic, "target semantic", "classes")
        self.data = RasterSource(coverage, "target", "image") if coverage else None
        check_same_crs([s for s in (self.ref, self.tgt, self.data) if s])
        if not max_offset or max_offset <= 0:
            raise InputError(f"the alignment needs the largest expected offset (MAX_OFFSET), "
                             f"a positive length, not {max_offset!r}")
        self.max_offset = max_offset
        self.max_rotation = max_rotation
        native = max(self.ref.grid.dx, self.tgt.grid.dx, cell or 0.0)
        self.box, self.centre, self.reach = self._extent(native)
        long_side = max(self.box[2] - self.box[0], self.box[3] - self.box[1])
        self.fine_cell = max(native, long_side / FINE_CELLS)
        self.coarse_cell = max(self.fine_cell * 2, long_side / COARSE_CELLS)
        # degrees between coarse angles: one coarse cell at the far end of the target's data
        self.coarse_step = math.degrees(self.coarse_cell / max(self.reach, self.coarse_cell))
        self.levels = {}
        self.areas = self._areas()

    # -- preparation ------------------------------------------------------------------

    def _extent(self, cell):
        """(search box, centre of the target's data, largest distance of its data from the
        centre): the box holds the target's data turned by any searched angle and shifted by
        any offset the prior allows."""
        x, y = self._data_points(cell)
        centre = ((x.min() + x.max()) / 2, (y.min() + y.max()) / 2)
        radius = float(np.max(np.hypot(x - centre[0], y - centre[1])))
        half = ((x.max() - x.min()) / 2, (y.max() - y.min()) / 2)
        box = search_box(centre, half, radius, self.max_rotation, self.max_offset + 4 * cell)
        return box, centre, radius + 2 * cell

    def _data_points(self, cell):
        """Map coordinates of the target's data cells, from a decimated read: the cells the
        coverage raster holds data at, else the target semantic raster's valid cells."""
        source = self.data or self.tgt
        got = source.read(source.grid.bounds, max(cell, source.grid.dx * 4), "nearest")
        if got is None:
            raise OverlapError(f"{source.what} raster {source.path} holds no cells")
        array, box = got
        rows, cols = np.nonzero(source.valid(array))
        if len(rows) == 0:
            raise OverlapError(f"{source.what} raster {source.path} holds no data")
        return box.to_map(cols + 0.5, rows + 0.5)

    def _areas(self):
        """m² of paint per group on each side (reference: within the search box)."""
        fine = self.level("fine")
        cell2 = fine[0].grid.dx * fine[0].grid.dy
        return {side: {g: float(a.sum() * cell2) for g, a in layer.groups.items()}
                for side, layer in zip(("reference", "target"), fine)}

    def level(self, name):
        """(reference Layer on the search box, target Layer on its own north-up grid)."""
        if name not in self.levels:
            cell = self.fine_cell if name == "fine" else self.coarse_cell
            ref_grid = Grid.covering(self.box, cell, self.ref.grid.crs_wkt)
            x0, y0, x1, y1 = self.tgt.grid.bounds
            tgt_grid = Grid.covering((max(x0, self.box[0]), max(y0, self.box[1]),
                                      min(x1, self.box[2]), min(y1, self.box[3])), cell)
            self.levels[name] = (_layer(self.ref, None, ref_grid),
                                 _layer(self.tgt, self.data, tgt_grid))
        return self.levels[name]

    @property
    def tolerance(self):
        """Map distance within which two hypotheses are the same one."""
        return max(SAME_CELLS * self.fine_cell, SAME_M)

    @property
    def fine_step(self):
        """Degrees between the angles the fine level tries around a coarse one."""
        return self.coarse_step / (2 * FINE_ANGLES)

    @property
    def alternative_distance(self):
        """Map distance beyond which a hypothesis is an alternative to the best."""
        return max(ALTERNATIVE_CELLS * self.fine_cell, ALTERNATIVE_M)

    @property
    def data_bounds(self):
        """Map bounds of the target's data (its coverage at the fine level)."""
        _, tgt = self.level("fine")
        box = _support(tgt.coverage > 0.5)
        if box is None:
            return tgt.grid.bounds
        r0, r1, c0, c1 = box
        x0, y1 = tgt.grid.to_map(c0, r0)
        x1, y0 = tgt.grid.to_map(c1, r1)
        return float(x0), float(y0), float(x1), float(y1)

    def require_paint(self):
        """Raise RefusedError naming the side(s) with too little paint to align on."""
        short = [(side, areas[ALL], path) for (side, areas), path in
                 zip(self.areas.items(), (self.ref.path, self.tgt.path))
                 if areas[ALL] < MIN_PAINT_AREA]
        if short:
            said = "; ".join(f"the {side} semantic raster {path} marks {area:.1f} m² of paint "
                             f"where the two overlap" for side, area, path in short)
            raise RefusedError(f"too few road markings to align on: {said} (at least "
                               f"{MIN_PAINT_AREA:g} m² on each side are needed)")

    def voting_groups(self):
        """Groups with enough paint on both sides to vote (all paint always votes)."""
        a = self.areas
        return [g for g in (ALL, *GROUPS) if g == ALL or
                min(a["reference"][g], a["target"][g]) >= MIN_GROUP_AREA]

    # -- search -----------------------------------------------------------------------

    def run(self, progress=NO_PROGRESS):
        """(best Hypothesis, best distinct alternative or None, all refined candidates)."""
        coarse = self._coarse(progress)
        if not coarse:
            raise RefusedError("the markings of the two sensors meet nowhere within the prior "
                               f"(±{self.max_offset:g} m, ±{self.max_rotation:g}°); raise "
                               "MAX_OFFSET or MAX_ROTATION if the point cloud may be off by "
                               "more")
        refined = [self._refine(h) for h in coarse]
        refined.sort(key=lambda h: -h.score)
        best = refined[0]
        alternatives = [h for h in refined[1:] if self.distinct(best, h)]
        period = self._period_alternative(best)
        if period is not None:
            alternatives.append(period)
        alternative = max(alternatives, key=lambda h: h.score, default=None)
        return best, alternative, refined

    def _coarse(self, progress):
        ref, tgt = self.level("coarse")
        cell, step = ref.grid.dx, self.coarse_step
        n = max(1, math.ceil(self.max_rotation / step - 1e-9)) if self.max_rotation > 0 else 0
        angles = np.linspace(-n * step, n * step, 2 * n + 1) if n else np.zeros(1)
        reach = max(1, math.ceil(self.max_offset / cell))
        found = []
        for k, angle in enumerate(angles):
            surface = self._surface(ref, tgt, float(angle), (0.0, 0.0), reach)
            found += [Hypothesis(float(angle), s, v) for s, v in
                      _peaks(surface, reach, cell, self.max_offset, PEAKS_PER_ANGLE)]
            progress.step((k + 1) / len(angles))
        found.sort(key=lambda h: -h.score)
        chosen = []
        for h in found:
            if len(chosen) == CANDIDATES:
                break
            if all(self.distinct(h, c, cells=2.0 * cell) for c in chosen):
                chosen.append(h)
        return chosen

    def _refine(self, h):
        """The best fine-level hypothesis near a coarse one (sub-cell shift and angle)."""
        ref, tgt = self.level("fine")
        cell = ref.grid.dx
        reach = math.ceil(1.5 * self.coarse_cell / cell)
        step = self.fine_step
        scored = []
        for k in range(-FINE_ANGLES, FINE_ANGLES + 1):
            angle = h.angle + k * step
            surface = self._surface(ref, tgt, angle, h.shift, reach)
            (dc, dr), value = _subpixel_max(surface)
            scored.append(Hypothesis(angle, (h.shift[0] + (dc - reach) * cell,
                                             h.shift[1] - (dr - reach) * cell), value))
        best = max(range(len(scored)), key=lambda i: scored[i].score)
        if 0 < best < len(scored) - 1 and step > 0:
            # the angle between fine samples: a parabola through the best three
            s = [scored[best + j].score for j in (-1, 0, 1)]
            off = _parabola_offset(*s)
            b = scored[best]
            return Hypothesis(b.angle + off * step, b.shift, b.score)
        return scored[best]

    def _period_alternative(self, best):
        """The best fine-level shift at the best angle that is distinct from the best: a
        repeated pattern (crossing stripes, dashes) shows here as a second peak."""
        ref, tgt = self.level("fine")
        cell = ref.grid.dx
        reach = max(1, math.ceil(self.max_offset / cell))
        surface = self._surface(ref, tgt, best.angle, best.shift, reach)
        for (dx, dy), value in _peaks(surface, reach, cell, np.inf, 8):
            shift = (best.shift[0] + dx, best.shift[1] + dy)
            if math.hypot(dx, dy) > self.alternative_distance and \
                    math.hypot(*shift) <= self.max_offset:
                return Hypothesis(best.angle, shift, value)
        return None

    def reaches_edge(self, h):
        """Whether hypothesis h lies within a coarse cell of the prior's largest offset."""
        return math.hypot(*h.shift) > self.max_offset - self.coarse_cell

    def distinct(self, a, b, cells=None):
        """Whether two hypotheses put the target's data farther apart than `cells` (map
        units; default: the alternative distance)."""
        tol = cells if cells is not None else self.alternative_distance
        turn = math.radians(abs(a.angle - b.angle)) * self.reach
        return math.hypot(a.shift[0] - b.shift[0], a.shift[1] - b.shift[1]) + turn > tol

    def _surface(self, ref, tgt, angle, shift, reach):
        """Score (mean over voting groups of normalised correlation) of the hypotheses
        (angle, shift + δ) for every δ within ±reach cells: a (2·reach+1)² array, row r /
        column c meaning δ = ((c − reach)·cell, −(r − reach)·cell)."""
        h = Hypothesis(angle, shift, 0.0).affine(self.centre)
        view = View(ref.grid, h.inverse())
        mask = view.warp(tgt.coverage, tgt.grid)
        box = _support(mask > 0.5)
        if box is None:
            return np.zeros((2 * reach + 1, 2 * reach + 1), np.float32)
        r0, r1, c0, c1 = box
        m = mask[r0:r1, c0:c1]
        total = np.zeros((2 * reach + 1, 2 * reach + 1), np.float64)
        groups = self.voting_groups()
        for g in groups:
            t = view.warp(tgt.groups[g], tgt.grid)[r0:r1, c0:c1] * m
            r = _crop(ref.groups[g], r0 - reach, r1 + reach, c0 - reach, c1 + reach)
            num = cv2.matchTemplate(r, t, cv2.TM_CCORR)
            energy = cv2.matchTemplate(r * r, m, cv2.TM_CCORR)
            tt = float((t * t).sum())
            total += np.where(energy > 0, num / np.sqrt(np.maximum(energy, 1e-12) * tt + 1e-12),
                              0.0)
        return (total / len(groups)).astype(np.float32)

    def polish(self, transform):
        """`transform` adjusted (as an affine) so that all the paint of both sensors meets
        at the fine level, by ECC over the whole overlap; None when ECC does not converge.
        A fit from a few matches on two markings can be off by decimetres at the far end of
        the data; every marking of the overlap pins it."""
        ref, tgt = self.level("fine")
        view = View(ref.grid, transform.inverse())
        moving = view.warp(tgt.groups[ALL], tgt.grid)
        mask = (view.warp(tgt.coverage, tgt.grid) > 0.5).astype(np.uint8)
        warp = np.eye(2, 3, dtype=np.float32)
        try:
            _, warp = cv2.findTransformECC(ref.groups[ALL], moving, warp, cv2.MOTION_AFFINE,
                                           POLISH_CRITERIA, mask, 5)
        except cv2.error:
            return None
        # warp: reference pixel → where the target seen through `transform` shows it
        g = ref.grid
        pixel = np.array([[g.dx, 0, g.x0 + 0.5 * g.dx], [0, -g.dy, g.y0 - 0.5 * g.dy],
                          [0, 0, 1]])
        shown = pixel @ np.vstack([warp, [0, 0, 1]]) @ np.linalg.inv(pixel)
        return Affine.from_matrix(np.linalg.inv(shown)).compose(transform)

    def score(self, transform):
        """Per voting group and overall, the normalised correlation of both sensors'
        markings under `transform` (target → reference), at the fine level."""
        ref, tgt = self.level("fine")
        view = View(ref.grid, transform.inverse())
        mask = view.warp(tgt.coverage, tgt.grid)
        out = {}
        for g in self.voting_groups():
            t = view.warp(tgt.groups[g], tgt.grid) * mask
            r = ref.groups[g]
            num = float((r * t).sum())
            den = math.sqrt(float((r * r * mask).sum()) * float((t * t).sum()))
            out[g] = num / den if den > 0 else 0.0
        out["overall"] = float(np.mean(list(out.values()))) if out else 0.0
        return out


def _layer(source, data, grid):
    """Marking groups of `source` (and its data coverage) resampled onto `grid`: read at
    about a third of the grid's cell, blurred by one grid cell (anti-aliasing and a smooth
    correlation peak), then sampled."""
    fine = max(min(source.grid.dx, source.grid.dy), grid.dx / 3)
    got = source.read(grid.bounds, fine, "nearest")
    if got is None:
        zeros = np.zeros((grid.height, grid.width), np.float32)
        return Layer(grid, {g: zeros for g in (ALL, *GROUPS)}, zeros)
    array, box = got
    ids = np.where(source.valid(array), array, 0)
    sigma = grid.dx / box.dx
    view = View(grid)

    def resample(mask):
        blurred = cv2.GaussianBlur(mask.astype(np.float32), (0, 0), sigma)
        return view.warp(blurred, box)

    groups = {ALL: resample(ids > 0)}
    for g, members in GROUPS.items():
        groups[g] = resample(np.isin(ids, members))
    if data is None:
        coverage = resample(source.valid(array))
    else:
        got = data.read(grid.bounds, fine, "nearest")
        coverage = (view.warp(data.valid(got[0]).astype(np.float32), got[1], cv2.INTER_NEAREST)
                    if got is not None else np.zeros((grid.height, grid.width), np.float32))
    return Layer(grid, groups, coverage)


def _support(mask):
    """(row0, row1, col0, col1) bounding the True cells, or None."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return None
    return rows[0], rows[-1] + 1, cols[0], cols[-1] + 1


def _crop(array, r0, r1, c0, c1):
    """array[r0:r1, c0:c1], zero where the range leaves the array."""
    out = np.zeros((r1 - r0, c1 - c0), np.float32)
    h, w = array.shape
    a0, a1, b0, b1 = max(r0, 0), min(r1, h), max(c0, 0), min(c1, w)
    if a1 > a0 and b1 > b0:
        out[a0 - r0:a1 - r0, b0 - c0:b1 - c0] = array[a0:a1, b0:b1]
    return out


def _peaks(surface, reach, cell, max_offset, count):
    """Up to `count` local maxima of a score surface within the prior disc, best first, as
    ((dx, dy) map units, score)."""
    rows, cols = np.mgrid[:surface.shape[0], :surface.shape[1]]
    dx, dy = (cols - reach) * cell, -(rows - reach) * cell
    inside = np.hypot(dx, dy) <= max_offset + 1e-9
    local = (surface >= cv2.dilate(surface, np.ones((3, 3), np.uint8))) & inside & (surface > 0)
    if not local.any() and (inside & (surface > 0)).any():
        # the scores still climb at the prior's edge: its best cell (the verification then
        # says the best alignment lies at the edge of the prior)
        local = inside & (surface == surface[inside].max())
    order = np.argsort(-surface[local])[:count]
    return [((float(dx[local][i]), float(dy[local][i])), float(surface[local][i]))
            for i in order]


def _subpixel_max(surface):
    """((col, row) of the maximum with parabolic sub-cell offsets, its value)."""
    r, c = np.unravel_index(int(np.argmax(surface)), surface.shape)
    value = float(surface[r, c])
    dc = _parabola_offset(*surface[r, c - 1:c + 2]) if 0 < c < surface.shape[1] - 1 else 0.0
    dr = _parabola_offset(*surface[r - 1:r + 2, c]) if 0 < r < surface.shape[0] - 1 else 0.0
    return (c + dc, r + dr), value


def _parabola_offset(left, centre, right):
    """Offset (−0.5..0.5) of the vertex of the parabola through three equally spaced
    samples whose middle one is the largest."""
    den = left - 2 * centre + right
    return float(np.clip(0.5 * (left - right) / den, -0.5, 0.5)) if den < 0 else 0.0
