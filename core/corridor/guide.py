"""A second try for segments the verification refused between trusted ones.

Markings that repeat (crossing stripes, dashes) can be explained almost as well by an
alignment a repeat away, so the verification doubts such a segment, or fails it when its
matches locked onto a repeat. Its trusted neighbours, a segment or two away on each side,
say where it lies far closer than a repeat: the drift bends the correction by centimetres
over a hundred metres. So the segment is registered again with its points
first moved by the correction the first pass gives at its centre, within a prior of
GUIDE_OFFSET and GUIDE_ROTATION about it. The repeats then lie outside the prior; a truth
outside it would put the best alignment at the prior's edge, which the verification doubts.
The second try's verdict counts as any segment's does, and its knot names the neighbours
it came from.
"""
import os

from ..transform import Affine
from .correction import KEYS

GUIDE_OFFSET = 0.3       # metres: well under the repeats' 0.5–1 m, well over the bend
GUIDE_ROTATION = 0.5     # degrees: the heading drifts by hundredths of a degree
GUIDE_REACH = 2          # segments to the nearest trusted one, on each side
GUIDED = "guided"        # the second try's subfolder of the segment's folder
VERIFIED = ("doubtful", "failed")    # verdicts of a verification that ran


def guide_specs(results, specs, corridor):
    """Task specs (run_segment's) of the second try of every segment it may help: refused by
    its verification, with a trusted segment within GUIDE_REACH on each side (a guide's
    `between` names the nearest two). Next to a trusted segment on one side only, a second
    try was measured to add as much error as it took away: where the first try found the
    markings ambiguous, the guided one is often poorly fixed along the road as well, and
    with nothing on the far side to hold it that error stays."""
    trusted = trusted_segments(corridor)
    out = []
    for result, spec in zip(results, specs):
        i = result["index"]
        if result.get("status") != "refused" or result.get("verdict") not in VERIFIED:
            continue
        before = [j for j in trusted if i - GUIDE_REACH <= j < i]
        after = [j for j in trusted if i < j <= i + GUIDE_REACH]
        if not before or not after:
            continue
        coefs = corridor.coefficients([result["centre"]])[0]
        out.append({**spec, "folder": os.path.join(spec["folder"], GUIDED),
                    "params": {**spec["params"], "max_offset": GUIDE_OFFSET,
                               "max_rotation": GUIDE_ROTATION},
                    "guide": {"transform": dict(zip(KEYS, map(float, coefs))),
                              "between": [max(before), min(after)]}})
    return out


def trusted_segments(corridor):
    """Indices of the segments whose knots the corridor trusts."""
    return {k["segment"] for k in corridor.knots if not k["bridged"]}


def placed_by(between):
    """Where the guide came from, in words: "where segments 6 and 9 place it"."""
    return "where segments {} and {} place it".format(*between)


def guide_affine(spec):
    """The affine a spec's points are moved by first (None without a guide)."""
    guide = spec.get("guide")
    return Affine(**guide["transform"]) if guide else None


def merged(results, second):
    """The results with each second try in place of the first where it registered; where it
    did not, the first stays, its reason saying what the second try found."""
    by_index = {r["index"]: r for r in second}
    out = []
    for first in results:
        again = by_index.get(first["index"])
        if again is None:
            out.append(first)
        elif again.get("status") == "ok":
            out.append({**again, "first_try": {k: first.get(k) for k in
                                               ("status", "verdict", "reason", "folder")}})
        else:
            said = str(first.get("reason", "")).rstrip(". ")
            out.append({**first, "reason": f"{said}. A second try within {GUIDE_OFFSET:g} m "
                        f"of {placed_by(again['guide']['between'])}: "
                        f"{again.get('status')}, verdict {again.get('verdict')}: "
                        f"{again.get('reason', '')}"})
    return out
