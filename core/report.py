"""Accuracy report files: JSON (everything), CSV (one row per point), HTML (tables and plots).

The plots are hand-written SVG, so the report needs no plotting library and opens anywhere.
"""
import csv
import html
import io

import numpy as np

from .atomic import write_json, write_text

CSV_FIELDS = ["gcp_id", "role", "origin", "src_x", "src_y", "dst_x", "dst_y", "dx", "dy", "d2",
              "loo_dx", "loo_dy"]


def write_reports(rows, summary, json_path=None, csv_path=None, html_path=None, title="",
                  extra=None):
    """Write whichever of the three report files is given a path."""
    if json_path:
        write_json(json_path, {"summary": summary, "points": rows, **(extra or {})})
    if csv_path:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
        write_text(csv_path, buf.getvalue())
    if html_path:
        write_text(html_path, _html(rows, summary, title, extra or {}))


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4f}"
    return html.escape(str(v)) if v is not None else "–"


def _table(header, body):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    rows = "".join("<tr>" + "".join(f"<td>{_fmt(c)}</td>" for c in r) + "</tr>" for r in body)
    return f"<table><tr>{head}</tr>{rows}</table>"


def _summary_table(summary):
    keys = ["n", "rmse_x", "rmse_y", "rmse_2d", "mean_2d", "max_2d", "share_under_5cm",
            "share_under_10cm"]
    groups = [g for g in ("control", "check", "control_leave_one_out") if g in summary]
    return _table(["set"] + keys, [[g] + [summary[g].get(k) for k in keys] for g in groups])


def vector_plot_svg(rows, size=420, pad=30):
    """Residual vectors at the points' map positions, exaggerated to be visible."""
    if not rows:
        return "<p>No enabled points.</p>"
    xy = np.array([[r["dst_x"], r["dst_y"]] for r in rows])
    d = np.array([[r["dx"], r["dy"]] for r in rows])
    lo, span = xy.min(axis=0), max(np.ptp(xy, axis=0).max(), 1e-9)
    scale = (size - 2 * pad) / span
    longest = max(np.hypot(*d.T).max(), 1e-9)
    exag = 0.1 * span / longest      # longest arrow = a tenth of the extent
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}">',
             f'<rect width="{size}" height="{size}" fill="white" stroke="#999"/>']
    for (x, y), (dx, dy), r in zip(xy, d, rows):
        px, py = pad + (x - lo[0]) * scale, size - pad - (y - lo[1]) * scale
        qx, qy = px + dx * exag * scale, py - dy * exag * scale
        colour = "#1f77b4" if r["role"] == "control" else "#d62728"
        parts.append(f'<line x1="{px:.1f}" y1="{py:.1f}" x2="{qx:.1f}" y2="{qy:.1f}" '
                     f'stroke="{colour}" stroke-width="2"/>'
                     f'<circle cx="{px:.1f}" cy="{py:.1f}" r="3" fill="{colour}"/>'
                     f'<text x="{px + 4:.1f}" y="{py - 4:.1f}" font-size="9">'
                     f'{html.escape(r["gcp_id"])}</text>')
    parts.append(f'<text x="{pad}" y="16" font-size="11">arrows ×{exag:.0f}; blue control, '
                 'red check</text></svg>')
    return "".join(parts)


def histogram_svg(rows, width=420, height=200, bin_cm=1.0):
    """Histogram of 2D residuals in centimetres."""
    d = np.array([r["d2"] * 100 for r in rows])
    if len(d) == 0:
        return ""
    edges = np.arange(0, max(d.max(), bin_cm) + bin_cm, bin_cm)
    counts, _ = np.histogram(d, edges)
    bar_w = (width - 40) / len(counts)
    top = max(counts.max(), 1)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}">']
    for i, c in enumerate(counts):
        h = (height - 40) * c / top
        parts.append(f'<rect x="{30 + i * bar_w:.1f}" y="{height - 20 - h:.1f}" '
                     f'width="{bar_w - 1:.1f}" height="{h:.1f}" fill="#4c78a8"/>')
    parts.append(f'<text x="30" y="{height - 5}" font-size="10">0</text>'
                 f'<text x="{width - 60}" y="{height - 5}" font-size="10">{edges[-1]:.0f} cm'
                 f'</text><text x="30" y="12" font-size="10">2D residual, count per '
                 f'{bin_cm:g} cm (max {top})</text></svg>')
    return "".join(parts)


VERDICT_COLOURS = {"ok": "#2e7d32", "doubtful": "#ef6c00", "failed": "#c62828"}


# what a transform was fitted from (the verification block's `source`), in words
SOURCES = {"matches": "the kept matches, refined on the windows",
           "alignment": "the alignment of the whole overlap, refined on the windows (the "
                        "matches were too few or not accepted)"}


def _verdict(verification):
    """The verification's verdict in colour, with its reasons and the markings' agreement."""
    if not verification:
        return ""
    verdict = verification["verdict"]
    reasons = "".join(f"<li>{html.escape(r)}</li>" for r in verification["reasons"])
    agreement = verification.get("agreement") or {}
    table = _table(["marking group", "agreement"], [[g, v] for g, v in agreement.items()]) \
        if agreement else ""
    source = SOURCES.get(verification.get("source"))
    source = f"<p>Transform from {html.escape(source)}.</p>" if source else ""
    return (f'<h2>Verification: <span style="color:{VERDICT_COLOURS.get(verdict, "black")}">'
            f'{html.escape(verdict)}</span></h2>{source}<ul>{reasons}</ul>{table}')


def _html(rows, summary, title, extra):
    point_rows = [[r["gcp_id"], r["role"], r["origin"], r["dx"], r["dy"], r["d2"],
                   r.get("loo_dx"), r.get("loo_dy")] for r in rows]
    info = "".join(f"<li><b>{html.escape(str(k))}</b>: {html.escape(str(v))}</li>"
                   for k, v in extra.items() if not isinstance(v, (dict, list)))
    return f"""<!DOCTYPE html><html><head><meta charset="utf-8">
<title>{html.escape(title or 'Accuracy report')}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}</style></head><body>
<h1>{html.escape(title or 'Accuracy report')}</h1>{_verdict(extra.get("verification"))}
<ul>{info}</ul>
<h2>Summary (metres)</h2>{_summary_table(summary)}
<h2>Residual vectors</h2>{vector_plot_svg(rows)}
<h2>Residual histogram</h2>{histogram_svg(rows)}
<h2>Points (metres)</h2>
{_table(["id", "role", "origin", "dx", "dy", "2D", "LOO dx", "LOO dy"], point_rows)}
</body></html>"""
