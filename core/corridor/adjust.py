"""From the segments' results to one smooth correction along the drive.

A knot per segment, at the mean GPS time (or distance) of its points. A segment is trusted when
the chain registered it and its verification said ok (or doubtful, when the user accepts that),
and when it agrees with its trusted neighbours: a transform that moves the segment's centre
more than `max_jump` away from what its neighbours say there is an outlier. The knots are then
fitted together to the paint windows of the trusted segments (core/corridor/joint.py). Every
other knot is bridged: it follows its trusted neighbours, and it is flagged with the reason, so
no segment counts without its verdict. A bridged segment may still hold windows across the road
(`across_windows`, core/corridor/across.py): they fix its knot across the road only.
"""
import numpy as np

from ..errors import RefusedError
from .correction import KEYS, Corridor, track_parameter
from .joint import adjust

MAX_JUMP = 0.25     # metres


def build_corridor(results, crs, parameter, path, track, accept_doubtful=False,
                   max_jump=MAX_JUMP):
    """The Corridor of a run's segment results (those with points); `track` is the plan's."""
    rows = sorted((r for r in results if r.get("points")), key=lambda r: r["centre"])
    accepted = ("ok", "doubtful") if accept_doubtful else ("ok",)
    trust = [r.get("status") == "ok" and r.get("verdict") in accepted for r in rows]
    if not any(trust):
        raise RefusedError(_none_trusted(results))
    reasons = [None if t else _why(r) for r, t in zip(rows, trust)]
    for i in _outliers(rows, trust, max_jump):
        trust[i], reasons[i] = False, f"disagrees with its neighbours by more than {max_jump} m"
    good = [i for i, t in enumerate(trust) if t]
    track = np.asarray(track, float)
    at, coefs, knots = _knots(rows, trust, reasons, good, track)
    flagged = sorted({k["segment"] for k in knots if k["bridged"] and "edge" not in k})
    return Corridor(at, coefs, crs, parameter, path, knots,
                    extra={"flagged_segments": flagged, "trusted_segments": len(good),
                           "max_jump_m": max_jump, "adjustment": "joint, rigid knots"},
                    track=track)


def _knots(rows, trust, reasons, good, track):
    """(at, a–f, meta) of the knots: one per segment at its centre and one at each join
    between segments in the fit (trusted, or with windows across the road), plus one where
    the first of those begins and one where the last ends, so that every window lies between
    knots (a window past the end knot would be fitted by a correction that holds, and a
    drift along the drive would pass for a turn). Knots before and after those hold the end
    knots' a–f. Why joins too: linear between centres alone, even the truth's drift is up to
    1–1.2 cm off on the bench drives (0.4 cm with the joins)."""
    windows = [_fitted(r, t) for r, t in zip(rows, trust)]
    fit = [i for i, (t, w) in enumerate(zip(trust, windows)) if t or w]
    inner = range(fit[0], fit[-1] + 1)
    span = [rows[fit[0]]["lo"]]
    for i in inner:
        span += [rows[i]["centre"], rows[i]["hi"]]
    solved = adjust(span, _windows(rows, windows, track), track, per_segment=2)
    centres = np.array([r["centre"] for r in rows])
    at = np.concatenate([centres, span[:1], span[-1:], span[2:-1:2]])
    coefs = np.vstack([np.repeat(solved[:1], fit[0], axis=0), solved[1::2],
                       np.repeat(solved[-1:], len(rows) - 1 - fit[-1], axis=0),
                       solved[:1], solved[-1:], solved[2:-1:2]])
    meta = [_meta(r, t, why, _gap(r["centre"], centres[good]), w)
            for r, t, why, w in zip(rows, trust, reasons, windows)]
    ends = [{**meta[fit[0]], "edge": "start"}, {**meta[fit[-1]], "edge": "end"}]
    return at, coefs, meta + ends + [_join(meta[i], meta[i + 1]) for i in inner[:-1]]


def _join(before, after):
    """The knot where segment `before` ends and `after` begins: trusted when both are."""
    out = {**before, "edge": "join", "next_segment": after["segment"]}
    if after["bridged"] and not before["bridged"]:
        out.update(bridged=True, reason=f"joins segment {after['segment']}: {after['reason']}")
    return out


def _fitted(row, trusted):
    """The windows a row brings to the fit: its own when trusted, else those across the road
    (None when it brings none)."""
    w = row.get("windows") if trusted else row.get("across_windows")
    return w if w and len(w.get("src", [])) else None


def _windows(rows, windows, track):
    """(src, dst, information, parameter) of the rows' paint windows, stacked; each window's
    parameter from the stretch of the track near its segment's (so a long drive's track is
    not searched whole for every window, and a place the drive passes twice is placed by
    the pass that saw it)."""
    parts = []
    for r, w in zip(rows, windows):
        if not w:
            continue
        src = np.reshape(w["src"], (-1, 2))
        pad = (r["hi"] - r["lo"]) / 2
        near = (track[:, 0] >= r["lo"] - pad) & (track[:, 0] <= r["hi"] + pad)
        t, _ = track_parameter(track[near] if near.sum() >= 2 else track, src[:, 0], src[:, 1])
        t = np.clip(t, r["lo"], r["hi"])
        parts.append((src, np.reshape(w["dst"], (-1, 2)),
                      np.reshape(w["information"], (-1, 2, 2)), t))
    if not parts:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)), np.zeros(0)
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(4))


def _coefs(result):
    return [result["transform"][k] for k in KEYS]


def _why(result):
    if result.get("status") == "ok":
        return f"verification {result.get('verdict')}"
    return f"{result.get('status')}, verdict {result.get('verdict')}: {result.get('reason', '')}"


def _none_trusted(results):
    parts = [f"segment {r['index']}: {_why(r)}" for r in results]
    return ("no segment of the drive could be registered and verified, so there is nothing to "
            "correct it with (" + "; ".join(parts)[:2000] + "). Try longer segments "
            "(SEGMENT_LENGTH), a larger MAX_OFFSET, or check that the ortho covers the drive")


def _outliers(rows, trust, max_jump):
    """Trusted rows that disagree with the line through their trusted neighbours (one on
    each side) at the row's own centre point: the worst one first, then again without it, so
    one bad segment does not make its neighbours look bad."""
    good = [i for i, t in enumerate(trust) if t]
    out = []
    while len(good) >= 3:
        jumps = [_jump(rows, good[k - 1], good[k], good[k + 1]) for k in range(1, len(good) - 1)]
        worst = int(np.argmax(jumps))
        if jumps[worst] <= max_jump:
            break
        out.append(good.pop(worst + 1))
    return out


def _jump(rows, lo, i, hi):
    """How far row i's transform moves its centre point from where rows lo and hi say."""
    near = Corridor([rows[lo]["centre"], rows[hi]["centre"]],
                    [_coefs(rows[lo]), _coefs(rows[hi])], "")
    x0, y0, x1, y1 = rows[i]["bounds"]
    cx, cy, t = [(x0 + x1) / 2], [(y0 + y1) / 2], [rows[i]["centre"]]
    own = Corridor(t, [_coefs(rows[i])], "").apply(cx, cy, t)
    theirs = near.apply(cx, cy, t)
    return float(np.hypot(own[0] - theirs[0], own[1] - theirs[1])[0])


def _gap(at, trusted_at):
    """How far (in the parameter's units) a knot is from the nearest trusted knot."""
    return float(np.min(np.abs(trusted_at - at)))


def _meta(result, trusted, why, gap, windows):
    meta = {"segment": result["index"], "verdict": result.get("verdict"),
            "status": result.get("status"), "bridged": not trusted,
            "gap_to_trusted": gap, "kept_matches": result.get("kept"),
            "windows": len(windows["src"]) if windows else 0,
            "rmse_2d": result.get("rmse_2d")}
    if windows and not trusted:
        meta["across_only"] = True
    if result.get("guide"):      # a second try within its neighbours' prior (guide.py)
        meta["guided_by"] = result["guide"]["between"]
    if not trusted:
        meta["reason"] = why
    return meta
