"""What a run folder holds, in figures: counts of markings and matches, transform and RMSE.

Read from the files themselves, so the summary is the same whether the stages ran one by one,
all at once, or in an earlier session.
"""
import html
import json
import os
from collections import Counter

from qgis.core import QgsFeatureRequest, QgsRasterLayer, QgsVectorLayer

from ..core.corridor.correction import read_corridor_json
from ..core.transform import read_transform_json
from ..core.report import SOURCES
from .stages import corridor_files, files


def _count(path):
    if not os.path.exists(path):
        return None
    layer = QgsVectorLayer(path, "", "ogr")
    return layer.featureCount() if layer.isValid() else None


def _reasons(path):
    layer = QgsVectorLayer(path, "", "ogr")
    if not layer.isValid() or "reason" not in layer.fields().names():
        return {}
    request = QgsFeatureRequest().setFlags(QgsFeatureRequest.Flag.NoGeometry)
    request.setSubsetOfAttributes(["reason"], layer.fields())
    return dict(Counter(str(f["reason"] or "?") for f in layer.getFeatures(request)))


def _transform(path):
    affine, crs, doc = read_transform_json(path)
    ox, oy = (doc.get("conditioning_origin") or {}).get("src", (0.0, 0.0))
    tx, ty = affine.apply(ox, oy)
    parts = affine.decompose()
    res = doc.get("residuals") or {}
    return {"n": res.get("n"), "rmse_2d": res.get("rmse_2d"), "crs": crs,
            "shift": (float(tx - ox), float(ty - oy)), "rotation_deg": parts["rotation_deg"],
            "scale_ppm": 1e6 * ((parts["scale_x"] + parts["scale_y"]) / 2 - 1.0),
            "model": doc.get("model"), "auto": "model_selection" in doc,
            "refinement": doc.get("refinement") or {}, "warnings": doc.get("warnings") or [],
            "verification": doc.get("verification")}


def _accuracy(path):
    with open(path, encoding="utf-8") as fh:
        summary = json.load(fh)["summary"]
    return {group: {"n": summary[group].get("n"), "rmse_2d": summary[group].get("rmse_2d")}
            for group in ("control", "check")}


def folder_summary(folder, skip=()):
    """Figures of the products present in `folder` (keys only for files that exist), leaving
    out the FILES keys in `skip` (products of outdated stages)."""
    f = {k: ("" if k in skip else v) for k, v in files(folder).items()}
    out = {}
    if os.path.exists(f["intensity"]):
        layer = QgsRasterLayer(f["intensity"], "")
        out["intensity"] = {"width": layer.width(), "height": layer.height(),
                            "cell": layer.rasterUnitsPerPixelX()}
    for key in ("ortho_markings", "intensity_markings", "matches", "kept", "rejected"):
        n = _count(f[key])
        if n is not None:
            out[key] = n
    if "rejected" in out:
        out["rejected_by_reason"] = _reasons(f["rejected"])
    if os.path.exists(f["transform"]):
        out["transform"] = _transform(f["transform"])
    if os.path.exists(f["report_json"]):
        out["accuracy"] = _accuracy(f["report_json"])
    if os.path.exists(f["report"]):
        out["report"] = f["report"]
    corridor = corridor_files(folder)["corridor"]
    if os.path.exists(corridor):
        out["corridor"] = _corridor(corridor)
    return out


def _corridor(path):
    corridor = read_corridor_json(path)
    return {"segments": sum(1 for k in corridor.knots if "edge" not in k),
            "trusted": corridor.extra["trusted_segments"],
            "flagged": corridor.extra["flagged_segments"]}


def _cm(value):
    return "–" if value is None else f"{100 * value:.1f} cm"


def summary_rows(s):
    """(label, value) rows of a folder summary, in pipeline order."""
    rows = []
    if "intensity" in s:
        i = s["intensity"]
        rows.append(("Intensity", f"{i['width']} × {i['height']} px, {100 * i['cell']:.1f} cm"))
    found = [f"{s[k]} {side}" for k, side in (("ortho_markings", "ortho"),
                                              ("intensity_markings", "intensity")) if k in s]
    if found:
        rows.append(("Markings", " · ".join(found)))
    if "matches" in s:
        split = (f": {s['kept']} kept, {s['rejected']} rejected"
                 if "kept" in s and "rejected" in s else "")
        rows.append(("Matches", f"{s['matches']}{split}"))
    if s.get("rejected_by_reason"):
        rows.append(("Rejected by", ", ".join(f"{k} {v}" for k, v in
                                              sorted(s["rejected_by_reason"].items()))))
    if "transform" in s:
        t = s["transform"]
        alone = (t["verification"] or {}).get("source") == "alignment"
        rows.append(("Window RMSE" if alone else "Match RMSE",
                     f"{_cm(t['rmse_2d'])} ({t['n']} {'windows' if alone else 'matches'})"))
        rows.append(("Correction", f"shift {t['shift'][0]:+.3f}, {t['shift'][1]:+.3f} m · "
                                   f"rotation {t['rotation_deg']:+.3f}° · "
                                   f"scale {t['scale_ppm']:+.0f} ppm"))
        rows.append(("Model", f"{t['model']}{' (auto)' if t['auto'] else ''}"))
        rows.append(("Refinement", _refinement(t["refinement"])))
        rows += _verification(t["verification"])
        rows += [("Warning", w) for w in t["warnings"]]
    if "corridor" in s:
        c = s["corridor"]
        rows.append(("Corridor", f"{c['trusted']} of {c['segments']} segments trusted"))
        if c["flagged"]:
            rows.append(("Bridged", "segments " + ", ".join(map(str, c["flagged"])) +
                         " (from their neighbours; see the corridor report)",
                         VERDICT_COLOURS["doubtful"]))
    if "accuracy" in s:
        for group in ("control", "check"):
            a = s["accuracy"][group]
            if a["n"]:
                rows.append((f"{group.capitalize()} RMSE", f"{_cm(a['rmse_2d'])} "
                                                           f"({a['n']} points)"))
    return rows


# verdict of the transform's verification block → colour of its line
VERDICT_COLOURS = {"ok": "#1a7f37", "doubtful": "#d97700", "failed": "#c62828"}


def _verification(v):
    """Rows of a transform's `verification` block: the verdict in its colour, then each
    reason (nothing when the block is absent)."""
    if not isinstance(v, dict) or "verdict" not in v:
        return []
    verdict = str(v["verdict"])
    rows = [("Verification", verdict, VERDICT_COLOURS.get(verdict, "#7f7f7f"))]
    if v.get("source") in SOURCES:
        rows.append(("Transform from", SOURCES[v["source"]]))
    rows += [("", str(r), VERDICT_COLOURS.get(verdict, "#7f7f7f"))
             for r in v.get("reasons") or []]
    return rows


def _refinement(r):
    if r.get("applied"):
        return (f"{r['aligned']} windows aligned, transform moved up to "
                f"{_cm(r.get('change'))}")
    return r.get("note") or "not run"


def summary_line(s):
    """The run's outcome in one line, for the message bar."""
    parts = [f"{s['kept']} matches kept"] if "kept" in s else []
    if "corridor" in s:
        parts.append(f"{s['corridor']['trusted']} of {s['corridor']['segments']} corridor "
                     "segments trusted")
    check = s.get("accuracy", {}).get("check", {})
    if check.get("n"):
        parts.append(f"check RMSE {_cm(check['rmse_2d'])}")
    elif "transform" in s:
        parts.append(f"match RMSE {_cm(s['transform']['rmse_2d'])}")
    return ", ".join(parts)


def summary_html(s):
    """The summary as a small HTML table for a QLabel."""
    rows = summary_rows(s)
    if not rows:
        return "<i>No results in this folder yet.</i>"
    body = []
    for label, value, *colour in rows:
        text = html.escape(value)
        if colour:   # a verdict line: bold, in the verdict's colour
            text = f"<b style='color:{colour[0]}'>{text}</b>"
        body.append(f"<tr><td><b>{html.escape(label)}</b>&nbsp;&nbsp;</td><td>{text}</td></tr>")
    return f"<table>{''.join(body)}</table>"
