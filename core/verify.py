"""Is a transform supported by the data, independently of the matches that produced it?

The matches are found through the alignment, so they cannot tell whether that alignment is
wrong by a stripe. The markings can: under a right transform the two sensors' markings lie on
one another over the whole overlap, and no other alignment puts them there almost as well.
So a transform is checked against
- the markings themselves: the normalised correlation of both sensors' marking groups under
  it (overlap.OverlapSearch.score), against the best alignment the whole-overlap search found;
- the search: how far the transform departs from that best alignment, and whether another,
  distinct hypothesis explains the markings almost as well (ambiguity);
- the support: on how many distinct markings the windows that align under it lie (when it
  was refined on them), else the kept matches;
- the refinement: how many of the windows with markings on both sides align under it and
  how many show the same paint displaced (windows where the two segmentations differ say
  nothing either way), and,
  when another hypothesis is close to explaining the markings as well, how many align under
  that one refined the same way: a period-off lock on a crossing aligns the crossing's
  windows, not those of the dashes and arrows around it.
The verdict is `ok`, `doubtful` or `failed`, with the reasons in words (DESIGN.md contract).
"""
import math

import cv2
import numpy as np

from .classes import BY_ID
from .errors import RefusedError
from .match.overlap import ALL
from .match.refine import MAX_SHIFT
from .transform import Affine

OK, DOUBTFUL, FAILED = "ok", "doubtful", "failed"
FAIL_AMBIGUITY = 0.97     # another alignment explains the markings as well as this one
DOUBT_AMBIGUITY = 0.9     # ... almost as well
CONTRARY = 1.05          # a group prefers the alternative by this much: the groups disagree
MIN_EVIDENCE = 0.2        # a group whose markings agree less under the best says nothing
FAIL_RELATIVE = 0.8       # the transform explains the markings this much worse than the best
DOUBT_AGREEMENT = 0.3     # the markings agree this poorly under it, by class and as paint
MIN_MARKINGS = 2          # distinct markings that must hold aligned windows or kept matches
MATCHES_PER_MARKING = 2
MARKING_GAP = 0.6         # m: paint closer than this is one marking (a crossing's stripes)
MAX_SCALE_ERROR = 0.006   # both rasters are georeferenced: a scale off by more is a false fit
# windows with markings on both sides that show the same paint displaced: under right
# transforms of the robustness bench at most 22 % of them (where the segmentations draw a
# marking differently); under seed 1021's transform, 7 cm off at one end, 31 %
DISPLACED_SHARE = 0.3
# windows tests that back a transform from the alignment alone: no other hypothesis of the
# search holds windows of its own
DECISIVE = ("resolved", "unrivalled", "collapsed")
MATCHES, ALIGNMENT = "matches", "alignment"   # what the transform was fitted from
RIVAL_SHARE = 0.5         # windows only the alternative aligns, of the transform's: resolved
MIN_RIVAL_WINDOWS = 6     # … when the transform alone aligns at least this many


def verify(transform, alignment, kept, refinement=None, rival=None, source=MATCHES,
           windows=None):
    """The verification block of the transform JSON for `transform` (target → reference).

    alignment: the overlap.Alignment of the run, or None where no markings could be compared
    (then the verdict is at best doubtful); kept: the kept Matches; refinement: the
    refinement summary, if one ran; rival: the refine.Rival of the run: the windows
    that align under the transform, and under the search's other hypotheses when the
    alternative would make the verdict doubtful or failed. source: MATCHES when the
    transform was fitted on the kept matches, ALIGNMENT when it was refined from the
    whole-overlap alignment alone (then the windows must tell it apart from every other
    hypothesis of the search: nothing else backs it). windows: the WindowPairs the
    refinement ended on, the windows that align under the transform; without them (or
    when the windows test runs) the rival refines the transform to find them.
    """
    if alignment is None:
        return {"verdict": DOUBTFUL, "reasons": [
            "not verified: the markings of the two sensors could not be compared (no "
            "semantic rasters, or no markings on one side)"],
            "source": source, "support": support(kept, None)}
    search = alignment.search
    agreement = search.score(transform)
    at_best = search.score(alignment.transform)
    best_agreement = at_best["overall"]
    departure = _departure(transform, alignment.transform, search)
    ambiguity = _ambiguity(alignment, at_best)
    labels = _marking_labels(search)
    refined = bool(refinement and refinement.get("applied"))
    test_needed = _ambiguous(ambiguity) or source == ALIGNMENT
    mine = _own_windows(transform, rival, windows, refined, test_needed)
    windows_test = _windows_test(rival, alignment, mine) if mine and test_needed else None
    if ambiguity and windows_test:
        ambiguity["windows"] = windows_test
    edge = _at_prior_edge(alignment)
    parts = transform.decompose()
    block = {"source": source, "scale": [parts["scale_x"], parts["scale_y"]],
             "agreement": agreement, "best_alignment_agreement": best_agreement,
             "departure_m": departure, "tolerance_m": search.tolerance,
             "alternative_m": search.alternative_distance,
             "ambiguity": ambiguity, "windows_test": windows_test, "prior_edge": edge,
             "support": support(kept, search, labels),
             "window_support": window_support(mine[0], search, labels) if mine and refined
             else None,
             "areas": rival.agreement(transform, mine[0].marked if mine else None)
             if rival else None,
             "search": alignment.summary()}
    failed, doubts = _judge(block)
    verdict = FAILED if failed else DOUBTFUL if doubts else OK
    return {"verdict": verdict, "reasons": failed + doubts, **block}


def _judge(b):
    """(reasons to fail, reasons to doubt), in words a user can act on."""
    failed, doubts = [], []
    agreement = b["agreement"]["overall"]
    if b["departure_m"] > b["tolerance_m"]:
        said = (f"the transform departs by {b['departure_m']:.2f} m from the alignment all the "
                "markings of the overlap agree on")
        if b["prior_edge"]:     # the search was held back by the prior: it cannot refute
            doubts.append(f"{said} within the prior")
        else:
            failed.append(f"{said}: the matches locked onto a repeated pattern or a wrong "
                          "rotation")
    if b["best_alignment_agreement"] > 0 and \
            agreement < FAIL_RELATIVE * b["best_alignment_agreement"]:
        failed.append(f"the markings agree less under the transform ({agreement:.2f}) than "
                      f"under the best alignment of the overlap "
                      f"({b['best_alignment_agreement']:.2f})")
    if b["prior_edge"]:
        doubts.append(f"the best alignment lies past the edge of the prior ({b['prior_edge']}):"
                      " the point cloud may be off by more than MAX_OFFSET / MAX_ROTATION allow")
    off = max(abs(v - 1.0) for v in b["scale"])
    if off > MAX_SCALE_ERROR:
        failed.append(f"the transform scales by {off:.1%}, more than a georeferenced point "
                      f"cloud can be off ({MAX_SCALE_ERROR:.1%}): the matches are wrong")
    amb = b["ambiguity"]
    test = (amb or {}).get("windows") or {}
    if test.get("verdict") == "contrary":
        failed.append(f"another alignment {amb['distance_m']:.2f} m / "
                      f"{amb['rotation_deg']:.2f}° away aligns more windows of its own than the "
                      "transform does: the matches locked onto a repeated pattern")
    elif amb is not None and test.get("verdict") != "resolved":
        how = "as well" if amb["ratio"] >= FAIL_AMBIGUITY else "almost as well"
        said = (f"another alignment {amb['distance_m']:.2f} m / {amb['rotation_deg']:.2f}° "
                f"away explains every group of markings {how} (the one that best tells them "
                f"apart scores {amb['ratio']:.2f} of the best): the markings repeat without "
                "enough others to tell the repeats apart")
        if amb["ratio"] >= FAIL_AMBIGUITY:
            failed.append(said)
        elif amb["ratio"] >= DOUBT_AMBIGUITY:
            doubts.append(said)
        elif amb["contrary"] >= CONTRARY:
            doubts.append(f"the markings disagree on the alignment: "
                          f"{max(amb['by_group'], key=amb['by_group'].get)} prefer another "
                          f"alignment {amb['distance_m']:.2f} m / {amb['rotation_deg']:.2f}° "
                          "away")
    # the two segmentations may class a marking differently (a group at 0 whose paint lies
    # on the other sensor's), or one may mark paint the other does not: the markings agree
    # poorly only when neither their groups nor their paint lie on one another
    paint = b["agreement"].get(ALL, agreement)
    if max(agreement, paint) < DOUBT_AGREEMENT:
        doubts.append(f"the markings of the two sensors agree poorly under the transform "
                      f"(normalised correlation {agreement:.2f} by group, {paint:.2f} as "
                      "paint)")
    doubts += _support_doubts(b)
    a = b["areas"]
    if a and a["with_markings"] >= 4 and (a["displaced"] >= a["aligned"] or a["displaced"]
                                          >= DISPLACED_SHARE * a["with_markings"]):
        doubts.append(f"of the {a['with_markings']} areas with markings on both sides, "
                      f"{a['displaced']} show the same paint displaced under the transform "
                      f"(by {MAX_SHIFT:g} to {a['reach_cells']:g} cells) and "
                      f"{a['aligned']} aligned: it is likely off in part of the area")
    return failed, doubts


def _support_doubts(b):
    """A transform refined on the windows stands on the windows that align under it: they
    must lie on distinct markings, as the matches must where it stands on them. One from the
    alignment alone must also hold its own against the search's other hypotheses."""
    w = b["window_support"]
    if w is not None:
        what, count = "the windows that align under the transform", w["markings"]
    else:
        what, count = "the kept matches", b["support"]["markings"]
    doubts = []
    if count < MIN_MARKINGS:
        doubts.append(f"{what} lie on {count} distinct marking(s): one marking cannot fix a "
                      "transform over the whole area")
    test = b["windows_test"]
    if b["source"] == ALIGNMENT and (test is None or test["verdict"] not in DECISIVE):
        doubts.append("the transform comes from the alignment of the whole overlap alone "
                      "(the matches were too few or not accepted), and its windows do not "
                      "set it apart from the search's other hypotheses")
    return doubts


def _departure(transform, best, search):
    """Largest distance between where the two transforms put the target's data (m), once
    the best alignment takes the transform's scale: the search fixes scale at 1, and a lock
    onto a wrong repeat differs in shift or rotation, not in scale."""
    scale = math.sqrt(abs(transform.a * transform.d - transform.b * transform.c))
    best = Affine.similarity(scale, about=best.apply(*search.centre)).compose(best)
    return _largest_distance(transform, best, search.data_bounds)


def _largest_distance(one, other, bounds):
    """Largest distance between where two transforms put a grid over `bounds` (m)."""
    x0, y0, x1, y1 = bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, 9), np.linspace(y0, y1, 9))
    a, b = np.array(one.apply(gx, gy)), np.array(other.apply(gx, gy))
    return float(np.hypot(*(a - b)).max())


def _at_prior_edge(alignment):
    """Which bound of the prior the best alignment passes ("" when none). The coarse search
    stays inside the prior and the fine level refines around its peaks, a little past it; a
    best that reaches the prior's edge is searched for again past it (align_overlap). A best
    hypothesis outside the prior (by more than one fine step) is one whose scores still
    climbed at its edge, so the truth may lie beyond."""
    s, best = alignment.search, alignment.best
    prior = alignment.prior or s.max_offset
    edges = []
    if math.hypot(*best.shift) > prior + s.fine_cell:
        edges.append(f"a shift of {math.hypot(*best.shift):.2f} m for {prior:g} m")
    if abs(best.angle) > s.max_rotation + s.fine_step:
        edges.append(f"a rotation of {best.angle:.2f}° for ±{s.max_rotation:g}°")
    return " and ".join(edges)


def _own_windows(transform, rival, windows, refined, test_needed):
    """(WindowPairs that align under the transform, the transform as refined), or None.
    The windows test refines the transform as it refines each hypothesis, so the two
    compare alike; otherwise the refinement's last windows already are the ones that align
    under it."""
    if not rival or not (refined or test_needed):
        return None
    if test_needed or windows is None:
        return rival(transform)
    return windows, transform


def _ambiguity(alignment, at_best):
    """How well the best distinct alternative explains the markings, group by group.

    A repeated pattern (a crossing's stripes) scores almost as well one period off, and so
    does all the paint, which the pattern dominates; other markings (a stop line's ends, edge
    lines, arrows) tell the two apart. So the alternative is judged by the group that
    separates them best (`ratio`: its score over the best's), among the groups whose markings
    agree at all under the best; `contrary`, the largest ratio, shows a group that prefers
    the alternative (the groups then disagree). at_best: the groups' scores under the best."""
    alt, best = alignment.alternative, alignment.best
    if alt is None or best.score <= 0:
        return None
    search = alignment.search
    at_alt = search.score(alt.affine(search.centre))
    ratios = {g: at_alt[g] / v for g, v in at_best.items()
              if g != "overall" and v >= MIN_EVIDENCE}
    if not ratios:
        return None
    return {"ratio": min(ratios.values()), "contrary": max(ratios.values()),
            "overall_ratio": alt.score / best.score, "by_group": ratios,
            "distance_m": math.hypot(alt.shift[0] - best.shift[0], alt.shift[1] - best.shift[1]),
            "rotation_deg": alt.angle - best.angle,
            "alternative": {"rotation_deg": alt.angle, "shift": list(alt.shift),
                            "score": alt.score}}


def _ambiguous(amb):
    """Would the alternative make the verdict doubtful or failed?"""
    return amb is not None and (amb["ratio"] >= DOUBT_AMBIGUITY or amb["contrary"] >= CONTRARY)


def _windows_test(rival, alignment, mine):
    """The transform and the search's distinct hypotheses (its alternative among them), each
    refined the same way on the windows (rival), weighed by the windows that align under one
    and not under the other.

    A crossing's windows align under a hypothesis a stripe off as well, and a lane line's
    under any shift along it: the windows that align under both say nothing. Those that
    align under one only (the dashes, arrows and ends around the pattern) tell them apart.
    The verdicts: `contrary` when a hypothesis holds more of its own than the transform;
    otherwise, when every hypothesis that stays apart once refined holds at most RIVAL_SHARE
    as many as the transform (which holds at least MIN_RIVAL_WINDOWS), `resolved` if the
    alternative is among them (or there is none, and some other stays apart), `collapsed`
    if it walked onto the transform; else `undecided`; `unrivalled` when the search has no
    distinct hypothesis. Only `resolved` lifts the search's ambiguity: a hypothesis that
    walks back proves nothing about repeats the search did not list. mine: rival(transform).
    """
    search, best = alignment.search, alignment.best
    rivals = [h for h in alignment.candidates if search.distinct(h, best)]
    if alignment.alternative is not None and alignment.alternative not in rivals:
        rivals.append(alignment.alternative)
    if not rivals:
        return {"verdict": "unrivalled", "hypotheses": []}
    mine, refined = mine
    tested = []
    for h in rivals:
        theirs, other = rival(h.affine(search.centre))
        apart = _largest_distance(other, refined, search.data_bounds)
        tested.append({"alternative": h == alignment.alternative, "apart_m": apart})
        if apart >= search.tolerance:
            tested[-1].update(transform_only=_only(mine, theirs), windows_only=_only(theirs, mine))
    apart = [t for t in tested if "windows_only" in t]
    held = all(t["transform_only"] >= MIN_RIVAL_WINDOWS and
               t["windows_only"] <= RIVAL_SHARE * t["transform_only"] for t in apart)
    if any(t["windows_only"] > t["transform_only"] for t in apart):
        verdict = "contrary"
    elif held and apart and (alignment.alternative is None or
                             any(t["alternative"] for t in apart)):
        verdict = "resolved"
    elif held:
        verdict = "collapsed"
    else:
        verdict = "undecided"
    return {"verdict": verdict, "hypotheses": tested}


def _only(pairs, others):
    """How many windows align in `pairs` and not in `others` (both WindowPairs of the same
    windows: their reference ends are the windows' centres)."""
    seen = {tuple(np.round(p, 3)) for p in others.dst}
    return sum(tuple(np.round(p, 3)) not in seen for p in pairs.dst)


def support(kept, search, labels=None):
    """Distinct markings and classes that hold kept matches (their reference ends).
    labels: _marking_labels(search), when already at hand."""
    classes = sorted({int(c) for c in kept.dst_class if c > 0})
    out = {"matches": len(kept), "classes": [BY_ID[c].name for c in classes if c in BY_ID]}
    if search is None:
        out["markings"] = len(classes)
        return out
    ref, _ = search.level("fine")
    labels = _marking_labels(search) if labels is None else labels
    col, row = ref.grid.to_pixel(kept.dst[:, 0], kept.dst[:, 1])
    col, row = np.floor(col).astype(int), np.floor(row).astype(int)
    h, w = labels.shape
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    hit = labels[row[inside], col[inside]]
    ids, counts = np.unique(hit[hit > 0], return_counts=True)
    held = counts[counts >= MATCHES_PER_MARKING]
    out.update(markings=int(len(held)),
               largest_share=float(held.max() / len(kept)) if len(held) else 0.0)
    return out


def window_support(pairs, search, labels):
    """How many windows align (WindowPairs) and on how many distinct markings: each window
    counts for the marking that holds most of its reference paint."""
    ref, _ = search.level("fine")
    half = pairs.summary["window_m"] / 2 / ref.grid.dx
    cols, rows = ref.grid.to_pixel(pairs.dst[:, 0], pairs.dst[:, 1])
    held = set()
    for c, r in zip(cols, rows):
        box = labels[max(0, int(r - half)):max(0, int(r + half) + 1),
                     max(0, int(c - half)):max(0, int(c + half) + 1)]
        ids, counts = np.unique(box[box > 0], return_counts=True)
        if len(ids):
            held.add(int(ids[np.argmax(counts)]))
    return {"windows": len(pairs.dst), "markings": len(held)}


def _marking_labels(search):
    ref, _ = search.level("fine")
    return _markings(ref.groups[ALL], ref.grid.dx)


def _markings(paint, cell):
    """Labels of the distinct markings: paint closed over MARKING_GAP (a crossing's stripes
    are one marking, separate dashes are not)."""
    size = max(1, int(round(MARKING_GAP / cell)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    mask = cv2.morphologyEx((paint > 0.25).astype(np.uint8), cv2.MORPH_CLOSE, kernel)
    # a keypoint sits on a marking's edge or corner, up to a few cells outside the paint
    mask = cv2.dilate(mask, np.ones((5, 5), np.uint8))
    return cv2.connectedComponents(mask, connectivity=8)[1]


def require_accepted(verification, accept_doubtful, details=""):
    """Raise RefusedError with the reasons and what to try unless the verdict is ok (or
    doubtful and accepted). details: where the full verification was written."""
    verdict = verification["verdict"]
    if verdict == OK or (verdict == DOUBTFUL and accept_doubtful):
        return
    accept = ("accept it with ACCEPT_DOUBTFUL=true if you have checked it, or "
              if verdict == DOUBTFUL else "")
    raise RefusedError(
        f"the transform was not accepted: verification {verdict}: "
        f"{'; '.join(verification['reasons'])}. No transform was written{details}. What to "
        f"try: {accept}add control points by hand (the control-point editor), give a tighter "
        "prior (MAX_OFFSET, MAX_ROTATION) if you know the error is smaller, or register a "
        "larger area with more markings")
