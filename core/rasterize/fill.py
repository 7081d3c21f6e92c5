"""Hole filling: TIN (linear) interpolation of the cells that got no ground point, but only
inside gaps at most `max_gap` cells wide; wider holes (under a parked car, beyond the
scanner's reach) stay nodata rather than being invented.

The TIN is the Delaunay triangulation of the data cells' centres around the gaps (OpenCV's
Subdiv2D: several times faster than qhull on these point sets). Each triangle that spans a
gap is scan-converted: the empty cells inside it take the linear blend of its corners.

A lone empty cell with data on its four sides (the commonest gap by far) lies on both
diagonals of the square of those four, which is a tie in the lattice's triangulation: either
diagonal is a valid TIN, giving the mean of one opposite pair. It takes the mean of the
four, the average of both TINs, without triangulating at all.
"""
import cv2
import numpy as np
from scipy import ndimage

_CROSS = ndimage.generate_binary_structure(2, 1)
JITTER = 0.02     # cells: breaks the lattice's Delaunay ties, and survives float32 at 2000
TOL = 1e-3        # barycentric slack, so a cell on the edge between two triangles is filled
BLOCK = 16        # columns: the strips in which the triangulation's points are inserted


def gap_cells(has_data, max_gap):
    """Empty cells inside gaps no wider than `max_gap` cells.

    A morphological closing with a (max_gap+1)-cell square: it fills exactly the gaps the
    square cannot fit into, so a k×k hole or a k-wide strip is filled iff k <= max_gap.
    OpenCV's rectangle morphology, 25 times faster than scipy's grey_closing on a tile; the
    anchors are scipy's, so an even square closes the same cells.
    """
    if max_gap < 1:
        return np.zeros_like(has_data)
    k = max_gap + 1
    square = np.ones((k, k), np.uint8)
    grown = cv2.dilate(has_data.view(np.uint8), square, anchor=(k - 1 - k // 2,) * 2,
                       borderType=cv2.BORDER_CONSTANT, borderValue=0)
    closed = cv2.erode(grown, square, anchor=(k // 2,) * 2, borderType=cv2.BORDER_CONSTANT,
                       borderValue=0)
    return closed.astype(bool) & ~has_data


def tin_fill(values, has_data, max_gap, origin=(0, 0)):
    """(values with gaps filled, mask of the filled cells); other empty cells stay NaN.

    `origin` is the (row, col) of the window in the whole grid: the jitter is a function of
    the grid cell, so overlapping tiles triangulate alike.
    """
    targets = gap_cells(has_data, max_gap)
    out, filled = values.copy(), np.zeros_like(targets)
    lone = _fill_lone(values, has_data, targets, out, filled)
    targets &= ~lone
    if not targets.any():
        return out, filled
    rows, cols = _corners(has_data, targets, max_gap)
    if len(rows) < 3:
        return out, filled
    corners = np.column_stack([rows, cols]) + _jitter(rows + origin[0], cols + origin[1])
    tri = _delaunay(corners, values.shape)
    # Keep the triangles that can hold a gap cell: a lattice triangle with a cell inside or
    # on an edge has area >= 1 (Pick), and over a narrow gap no edge is longer than the
    # gap's diagonal (longer ones are slivers along the hull, joining far-apart cells).
    tri = tri[(_area(tri) > 0.75) & (_longest_edge(tri) <= np.sqrt(2) * (max_gap + 1) + 0.1)]
    _scan(tri[_boxes_hold(tri, targets)], values, targets, out, filled)
    return out, filled


def _fill_lone(values, has_data, targets, out, filled):
    """Fill the gap cells whose four neighbours hold data with their mean; their mask."""
    v = np.pad(values, 1, constant_values=np.nan)
    around = (v[:-2, 1:-1], v[2:, 1:-1], v[1:-1, :-2], v[1:-1, 2:])
    h = np.pad(has_data, 1)
    lone = targets & h[:-2, 1:-1] & h[2:, 1:-1] & h[1:-1, :-2] & h[1:-1, 2:]
    out[lone] = (sum(a[lone] for a in around) / 4).astype(out.dtype)
    filled |= lone
    return lone


def _boxes_hold(tri, targets):
    """Triangles whose bounding box holds a gap cell (a summed-area table count; OpenCV's
    makes it, with its zero first row and column, ten times faster than two cumsums)."""
    table = cv2.integral(targets.view(np.uint8))
    lo = np.clip(np.ceil(tri.min(axis=1) - TOL).astype(np.int64), 0, targets.shape)
    hi = np.clip(np.floor(tri.max(axis=1) + TOL).astype(np.int64) + 1, 0, targets.shape)
    count = (table[hi[:, 0], hi[:, 1]] - table[lo[:, 0], hi[:, 1]]
             - table[hi[:, 0], lo[:, 1]] + table[lo[:, 0], lo[:, 1]])
    return count > 0


def _corners(has_data, targets, max_gap):
    """Data cells that can be corners of a triangle over a gap cell.

    In the Delaunay triangulation of all data cells, a triangle covering an empty cell
    cannot have a corner whose four neighbours all hold data (its circumcircle would
    contain one of them), so only data cells on a gap's edge and near a gap are kept:
    the same triangles over the gaps, from a fraction of the points.
    """
    edge = has_data & ~ndimage.binary_erosion(has_data, _CROSS, border_value=1)
    reach = 2 * max_gap + 3
    near = cv2.dilate(targets.view(np.uint8), np.ones((reach, reach), np.uint8),
                      borderType=cv2.BORDER_REPLICATE).astype(bool)
    return np.nonzero(edge & near)


def _jitter(rows, cols):
    """A fixed small offset per grid cell: cell centres lie on a lattice, where Delaunay
    has ties (four corners on one circle) that would be broken differently per tile."""
    h = (rows.astype(np.int64) * 73856093) ^ (cols.astype(np.int64) * 19349663)
    return (np.column_stack([h & 1023, (h >> 10) & 1023]) / 1023.0 - 0.5) * JITTER


def _delaunay(corners, shape):
    """Triangles (n, 3, 2) as (row, col) corners."""
    subdiv = cv2.Subdiv2D((-1, -1, shape[1] + 2, shape[0] + 2))
    # Subdiv2D finds each new point's triangle by walking from the last one inserted: in
    # strips of BLOCK columns, consecutive points are near neighbours and the walks stay short
    # (0.31 s instead of 0.43 s in row order on a 100 m tile at 5 cm; the same triangles)
    rows, cols = corners[:, 0], corners[:, 1]
    order = np.lexsort((cols, rows, np.floor(cols) // BLOCK))
    subdiv.insert(np.ascontiguousarray(corners[order, ::-1], dtype=np.float32))  # (x=col, y=row)
    return subdiv.getTriangleList().reshape(-1, 3, 2)[:, :, ::-1].astype(np.float64)


def _area(tri):
    (r0, c0), (r1, c1), (r2, c2) = (tri[:, k].T for k in range(3))
    return np.abs((r1 - r0) * (c2 - c0) - (r2 - r0) * (c1 - c0)) / 2


def _longest_edge(tri):
    edges = tri - np.roll(tri, 1, axis=1)
    return np.sqrt((edges ** 2).sum(axis=2)).max(axis=1)


def _scan(tri, values, targets, out, filled):
    """Write the linear blend of each triangle's corners into the gap cells inside it.

    Triangles are grouped by the size of their bounding box, so each group is one
    vectorised barycentric test over its boxes' cells.
    """
    if not len(tri):
        return
    corner_values = values[np.rint(tri[..., 0]).astype(np.int64),
                           np.rint(tri[..., 1]).astype(np.int64)]          # (n, 3)
    lo = np.ceil(tri.min(axis=1) - TOL).astype(np.int64)                    # (n, 2)
    size = np.floor(tri.max(axis=1) + TOL).astype(np.int64) - lo + 1
    # one key per box size, in (h, w) order: a 1-D sort, many times faster than by rows
    key = size[:, 0] * (size[:, 1].max() + 1) + size[:, 1]
    order = np.argsort(key, kind="stable")
    bounds = np.flatnonzero(np.diff(key[order])) + 1
    for group in np.split(order, bounds):
        h, w = size[group[0]]
        dr, dc = np.divmod(np.arange(h * w), w)
        rows = lo[group, 0, None] + dr                                      # (g, h·w)
        cols = lo[group, 1, None] + dc
        weights = _barycentric(tri[group], rows, cols)                      # (g, h·w, 3)
        inside = weights.min(axis=2) >= -TOL
        inside &= (rows >= 0) & (rows < targets.shape[0]) & (cols >= 0) \
            & (cols < targets.shape[1])
        g, k = np.nonzero(inside)
        r, c = rows[g, k], cols[g, k]
        gap = targets[r, c]
        g, k, r, c = g[gap], k[gap], r[gap], c[gap]
        out[r, c] = (weights[g, k] * corner_values[group[g]]).sum(axis=1)
        filled[r, c] = True


def _barycentric(tri, rows, cols):
    """Barycentric coordinates (…, 3) of cells (rows, cols) in their triangle."""
    a, b, c = (tri[:, k, None, :] for k in range(3))                        # (g, 1, 2)
    p = np.stack([rows, cols], axis=-1).astype(np.float64)                  # (g, m, 2)

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    det = cross(b - a, c - a)
    l0 = cross(b - p, c - p) / det
    l1 = cross(c - p, a - p) / det
    return np.stack([l0, l1, 1.0 - l0 - l1], axis=-1)
