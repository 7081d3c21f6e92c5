"""The transform a run stands by: the kept matches' one, or the whole-overlap alignment's.

The matches are found through the alignment, and where the two sensors' markings differ in
detail they can be too few, or lock onto a repeated pattern, or bend the fit's scale; the
alignment of the whole overlap does not depend on them. So the matches' fit is refined on
the windows and verified first; when it is not accepted (or there is none), the alignment's
transform is refined on the windows the same way and verified with
`source=ALIGNMENT`, which asks its windows to set it apart from every other hypothesis of the
search, since no matches back it. The better verdict stands (the matches' on a tie); the
verification block says which source it came from and what the other one found.
"""
from dataclasses import dataclass, replace

from .errors import RefusedError
from .estimate import fit_transform
from .match.refine import (alignment_fit, refine_fit, residuals_under, rival_refiner,
                           window_matches)
from .progress import NO_PROGRESS
from .verify import ALIGNMENT, DOUBTFUL, FAILED, MATCHES, OK, verify

RANK = {OK: 0, DOUBTFUL: 1, FAILED: 2}
MIN_MATCHES = 6     # fewer kept matches do not fit a transform worth refining


@dataclass
class Decision:
    fit: object            # estimate.Fit: the transform, its residuals those of `pairs`
    refinement: dict       # the refinement's summary
    verification: dict     # the verification block (with "source" and "other")
    pairs: object          # Matches the products list: the kept matches, or the windows


def _direct(name, share, fn):
    return fn(NO_PROGRESS)


def stepper(progress, total=0.1):
    """A `stage` callable for decide handing each step its share of `progress` (the shares
    decide gives its steps add up to about `total`)."""
    done = [0.0]

    def stage(name, share, fn):
        lo, done[0] = done[0], min(done[0] + share / total, 1.0)
        return fn(progress.sub(lo, done[0]))
    return stage


def decide(kept, alignment, sides, *, model, refine=True, coverage=None, cell=None,
           too_few=None, stage=_direct):
    """Decision for the kept Matches.

    sides: (reference semantic, target semantic) raster paths, or None (then the matches'
    fit stands unrefined and unverified on markings); coverage: the target's data raster;
    too_few: the RefusedError the matches earned when they are too few to fit (then only
    the alignment is tried, and this is raised if it does not refine either); stage:
    callable(name, share of the progress, fn(progress)) that runs each step (the pipeline
    times them and reports their progress).
    """
    refinable = bool(refine and sides and alignment)
    tries, rivals = [], {}   # rivals: the hypotheses refined so far, for both verifications
    if too_few is None:
        fit = stage("estimate", 0.02, lambda p: fit_transform(kept.src, kept.dst, model))
        tries.append(_refined_try(MATCHES, fit, kept, alignment, sides, coverage, cell,
                                  refine and sides, stage, "", rivals))
    if refinable and (not tries or tries[0].verification["verdict"] != OK):
        start = alignment_fit(alignment, kept, model)
        alone = _refined_try(ALIGNMENT, start, kept, alignment, sides, coverage, cell, True,
                             stage, "_alignment", rivals)
        if alone.refinement["applied"]:
            tries.append(alone)
        elif too_few:
            r = alone.refinement
            raise RefusedError(f"{too_few}. Nor does the alignment of the whole overlap hold "
                               f"on its own: {r['aligned']} of the {r['with_markings']} windows "
                               "with markings on both sides align under it") from None
    if not tries:
        raise too_few
    chosen = min(tries, key=lambda t: RANK[t.verification["verdict"]])
    chosen.verification["other"] = [_said(t) for t in tries if t is not chosen]
    return chosen


def _refined_try(source, fit, kept, alignment, sides, coverage, cell, refine, stage, suffix,
                 rivals):
    refinement = {"applied": False, "note": "turned off" if sides else
                  "no semantic rasters given"}
    windows = None
    if refine:
        fit, refinement, windows = stage("refine" + suffix, 0.03, lambda p: refine_fit(
            fit, kept, *sides, coverage=coverage, cell=cell,
            search=alignment.search if alignment else None, progress=p))
    rival = alignment and sides and rival_refiner(fit, kept, *sides, coverage=coverage,
                                                  cell=cell, search=alignment.search,
                                                  done=rivals)
    verification = stage("verify" + suffix, 0.01, lambda p: verify(
        fit.transform, alignment, kept, refinement if sides else None, rival, source,
        windows))
    if source == MATCHES or not refinement["applied"]:
        return Decision(fit, refinement, verification, kept)
    # no matches back it: the products list the windows it stands on
    pairs = window_matches(rival(fit.transform)[0])
    if not len(pairs):
        return Decision(fit, refinement, verification, kept)
    return Decision(replace(fit, residuals=residuals_under(fit.transform, pairs)), refinement,
                    verification, pairs)


def _said(decision):
    v = decision.verification
    return {"source": v["source"], "verdict": v["verdict"], "reasons": v["reasons"]}
