"""The drift plot and the corridor report: the correction's shift along the drive against GPS
time, with each segment's own estimate (± its match RMSE) and the bridged segments marked."""
import html

import numpy as np

from ..atomic import write_text
from .correction import KEYS
from .guide import placed_by

COLOURS = {"x": "#1f77b4", "y": "#2ca02c"}


def _centre(result):
    x0, y0, x1, y1 = result["bounds"]
    return (x0 + x1) / 2, (y0 + y1) / 2


def _shift(coefs, x, y):
    a, b, c, d, e, f = coefs
    return a * x + b * y + e - x, c * x + d * y + f - y


def drift_points(corridor, results):
    """Rows (time, correction dx, dy, own dx, dy or None, rmse, bridged) per knot."""
    by_index = {r["index"]: r for r in results}
    rows = []
    for t, coefs, knot in zip(corridor.at, corridor.coefs, corridor.knots):
        r = by_index[knot["segment"]]
        x, y = _centre(r)
        # a segment's own estimate is drawn once, at its centre's knot
        own = _shift([r["transform"][k] for k in KEYS], x, y) \
            if r.get("transform") and "edge" not in knot else None
        rows.append((float(t), *_shift(coefs, x, y), own, r.get("rmse_2d"), knot["bridged"]))
    return rows


def drift_svg(rows, width=720, height=300, pad=45):
    """Correction dx, dy (cm) against GPS time; dots: the segments' own estimates."""
    t = np.array([r[0] for r in rows])
    values = [v for r in rows for v in r[1:3]] + [v for r in rows if r[3] for v in r[3]]
    lo, hi = min(values) * 100 - 5, max(values) * 100 + 5
    t0, t1 = t.min(), max(t.max(), t.min() + 1e-6)
    px = lambda v: pad + (v - t0) / (t1 - t0) * (width - 2 * pad)          # noqa: E731
    py = lambda v: height - pad - (v * 100 - lo) / (hi - lo) * (height - 2 * pad)  # noqa
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}">',
             f'<rect x="{pad}" y="{pad}" width="{width - 2 * pad}" height="{height - 2 * pad}" '
             'fill="none" stroke="#999"/>']
    for axis, k in (("x", 1), ("y", 2)):
        line = " ".join(f"{px(r[0]):.1f},{py(r[k]):.1f}" for r in rows)
        parts.append(f'<polyline points="{line}" fill="none" stroke="{COLOURS[axis]}"/>')
        for r in rows:
            if r[3] is not None:
                err = (r[4] or 0.0) * 100 / (hi - lo) * (height - 2 * pad)
                cx, cy = px(r[0]), py(r[3][k - 1])
                fill = "white" if r[5] else COLOURS[axis]
                parts.append(f'<line x1="{cx:.1f}" y1="{cy - err:.1f}" x2="{cx:.1f}" '
                             f'y2="{cy + err:.1f}" stroke="{COLOURS[axis]}"/>'
                             f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="3.5" fill="{fill}" '
                             f'stroke="{COLOURS[axis]}"/>')
            if r[5]:
                parts.append(f'<text x="{px(r[0]) - 4:.1f}" y="{py(r[k]) + 4:.1f}" '
                             'fill="red" font-size="12">×</text>')
    parts.append(f'<text x="{pad}" y="{height - 24}" font-size="12">GPS time {t0:.1f}–'
                 f'{t1:.1f} s; correction dx (blue), dy (green), {lo:.0f} to {hi:.0f} cm</text>'
                 f'<text x="{pad}" y="{height - 8}" font-size="12">dots: the segments\' own '
                 'estimates ± match RMSE (hollow: not trusted); red ×: bridged</text></svg>')
    return "".join(parts)


def _edge(knot):
    """A knot where the trusted stretch starts or ends, not at its segment's centre."""
    return f" ({knot['edge']})" if "edge" in knot else ""


def _note(knot):
    """Why a knot is bridged, or how a guided segment was registered."""
    if knot.get("across_only"):      # first: the table cuts long reasons short
        return (f"across the road its own {knot['windows']} windows hold it, along the road "
                f"its neighbours: {knot['reason']}")
    if knot.get("reason"):
        return str(knot["reason"])
    if knot.get("guided_by"):
        return f"registered on a second try, near {placed_by(knot['guided_by'])}"
    return ""


def write_corridor_report(path, corridor, results):
    """An HTML page: the drift plot and a table of the segments."""
    rows = drift_points(corridor, results)
    body = "".join(
        f"<tr><td>{k['segment']}{_edge(k)}</td><td>{t:.2f}</td><td>{html.escape(str(k['status']))}</td>"
        f"<td>{html.escape(str(k['verdict']))}</td><td>{'yes' if k['bridged'] else ''}</td>"
        f"<td>{dx * 100:.1f}</td><td>{dy * 100:.1f}</td>"
        f"<td>{html.escape(_note(k))[:300]}</td></tr>"
        for (t, dx, dy, *_), k in zip(rows, corridor.knots))
    write_text(path, "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Corridor "
               "correction</title></head><body><h1>Corridor correction</h1>"
               f"<h2>Drift along the drive</h2>{drift_svg(rows)}<h2>Segments</h2><table "
               "border='1'><tr><th>segment</th><th>knot (s)</th><th>status</th><th>verdict"
               "</th><th>bridged</th><th>dx (cm)</th><th>dy (cm)</th><th>note</th></tr>"
               f"{body}</table></body></html>")

