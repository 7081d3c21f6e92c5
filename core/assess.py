"""Accuracy of a transform against control points: residuals, RMSE, the paper's categories.

Residual = T(src) − dst, i.e. where the transform puts the point-cloud feature minus where the
ortho shows it, in map units. Control and check points are reported apart; leave-one-out
residuals show what each control point would have scored had it not been fitted.
"""
import numpy as np
from shapely.geometry import LineString

from .estimate import fit_transform, leave_one_out, residual_stats
from .report import write_reports
from .vector_io import write_layer

THRESHOLDS = (0.05, 0.10)  # the paper's accuracy categories, metres


def assess(transform, points, model="affine", fitted_on_points=False):
    """Residuals and statistics of `transform` on the enabled control points.

    fitted_on_points: the transform was fitted on these control points, so leave-one-out
    residuals are computed for them too.
    """
    enabled = [p for p in points if p.enabled]
    rows = []
    for p in enabled:
        x, y = transform.apply(p.src_x, p.src_y)
        rows.append({"gcp_id": p.gcp_id, "role": p.role, "origin": p.origin,
                     "src_x": p.src_x, "src_y": p.src_y, "dst_x": p.dst_x, "dst_y": p.dst_y,
                     "dx": float(x - p.dst_x), "dy": float(y - p.dst_y)})
    for r in rows:
        r["d2"] = float(np.hypot(r["dx"], r["dy"]))
    summary = {"n_points": len(points), "n_enabled": len(enabled)}
    for role in ("control", "check"):
        res = np.array([[r["dx"], r["dy"]] for r in rows if r["role"] == role]).reshape(-1, 2)
        summary[role] = _with_shares(residual_stats(res), res)
    if fitted_on_points:
        ctrl = [r for r in rows if r["role"] == "control"]
        loo = leave_one_out([[r["src_x"], r["src_y"]] for r in ctrl],
                            [[r["dst_x"], r["dst_y"]] for r in ctrl], model)
        for r, (lx, ly) in zip(ctrl, loo):
            r["loo_dx"], r["loo_dy"] = float(lx), float(ly)
        ok = loo[~np.isnan(loo).any(axis=1)]
        summary["control_leave_one_out"] = _with_shares(residual_stats(ok), ok)
    return rows, summary


def _with_shares(stats, res):
    d = np.hypot(res[:, 0], res[:, 1]) if len(res) else np.array([])
    for t in THRESHOLDS:
        stats[f"share_under_{int(round(t * 100))}cm"] = float((d <= t).mean()) if len(d) else None
    return stats


def gated_rmse(summary):
    """The RMSE a quality gate looks at: check points when there are any, else control."""
    group = "check" if summary["check"]["n"] else "control"
    return group, summary[group].get("rmse_2d")


def run_assessment(points, transform=None, model="affine", crs_wkt="", residuals_path=None,
                   json_path=None, csv_path=None, html_path=None, extra=None):
    """Assess `transform` (or, when None, a fit on the enabled control points) and write the
    residual layer and the reports. Returns (rows, summary, transform)."""
    fitted = transform is None
    if fitted:
        ctrl = [p for p in points if p.enabled and p.role == "control"]
        transform = fit_transform([[p.src_x, p.src_y] for p in ctrl],
                                  [[p.dst_x, p.dst_y] for p in ctrl], model).transform
    rows, summary = assess(transform, points, model, fitted_on_points=fitted)
    summary["transform_source"] = "fitted on the control points" if fitted else "given"
    if residuals_path:
        fields = [("gcp_id", str), ("role", str), ("origin", str), ("dx", float), ("dy", float),
                  ("d2", float), ("loo_dx", float), ("loo_dy", float)]
        feats = ((LineString([(r["dst_x"], r["dst_y"]),
                              (r["dst_x"] + r["dx"], r["dst_y"] + r["dy"])]),
                  {k: r.get(k, float("nan")) for k, _ in fields}) for r in rows)
        write_layer(residuals_path, "residuals", "LineString", fields, feats, crs_wkt)
    write_reports(rows, summary, json_path, csv_path, html_path, "Registration accuracy",
                  {"transform": transform.to_dict(""), **(extra or {})})
    return rows, summary, transform
