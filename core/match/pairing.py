"""One window pair: render both views, detect, match, and bring the matches to map coordinates
with their classes; matches below the score, or farther than the prior offset from where the
alignment puts them, are dropped here."""
import time
from dataclasses import dataclass

import numpy as np

from .views import View


@dataclass
class Pairs:
    src: np.ndarray        # (n, 2) target map coordinates
    dst: np.ndarray        # (n, 2) reference map coordinates
    score: np.ndarray
    src_class: np.ndarray
    dst_class: np.ndarray

    def __len__(self):
        return len(self.src)

    def subset(self, mask):
        return Pairs(self.src[mask], self.dst[mask], self.score[mask], self.src_class[mask],
                     self.dst_class[mask])

    @classmethod
    def concat(cls, parts):
        if not parts:
            return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.float32),
                       np.zeros(0, int), np.zeros(0, int))
        return cls(*(np.concatenate([getattr(p, f) for p in parts])
                     for f in ("src", "dst", "score", "src_class", "dst_class")))


class WindowMatcher:
    def __init__(self, method, reference, target, min_score, max_offset):
        self.method, self.reference, self.target = method, reference, target
        self.min_score, self.max_offset = min_score, max_offset
        self._cache = {}
        self.reset_counts()

    def reset_counts(self):
        """Start the counts (matches dropped, seconds, keypoints per pair) afresh."""
        self.dropped = {"score": 0, "prior": 0}
        self.seconds = {"render": 0.0, "detect": 0.0, "match": 0.0}
        self.keypoints = []          # (reference, target) per window pair

    def match(self, window, to_target, keep_reference=False):
        """Pairs of one window; the target is seen through `to_target` (window map → target
        map). keep_reference: remember the reference features for another call."""
        tgt_view = View(window.grid, to_target)
        tgt_image, tgt_classes = self._timed("render", self.target.render, tgt_view)
        reference = self._cache.pop(window.index, None)
        if reference is None:
            ref_view = View(window.grid)
            ref_image, ref_classes = self._timed("render", self.reference.render, ref_view)
            ref_features, tgt_features = self._timed("detect", self.method.detect_many,
                                                     [ref_image, tgt_image])
            reference = (ref_features, ref_view, ref_classes)
        else:
            tgt_features = self._timed("detect", self.method.detect, tgt_image)
        if keep_reference:
            self._cache[window.index] = reference
        ref_features, ref_view, ref_classes = reference
        self.keypoints.append((len(ref_features), len(tgt_features)))
        i_tgt, i_ref, score = self._timed("match", self.method.pair, tgt_features, ref_features)
        good = score >= self.min_score
        self.dropped["score"] += int((~good).sum())
        i_tgt, i_ref, score = i_tgt[good], i_ref[good], score[good]
        src = np.column_stack(tgt_view.to_map(*tgt_features.xy[i_tgt].T)).reshape(-1, 2)
        dst = np.column_stack(ref_view.to_map(*ref_features.xy[i_ref].T)).reshape(-1, 2)
        pairs = Pairs(src, dst, score, tgt_classes.at(src), ref_classes.at(dst))
        if self.max_offset:
            # the prior bounds the error left after the alignment the target is seen through
            expected = np.column_stack(to_target.inverse().apply(*src.T)).reshape(-1, 2)
            near = np.hypot(*(dst - expected).T) <= self.max_offset
            self.dropped["prior"] += int((~near).sum())
            pairs = pairs.subset(near)
        return pairs

    def _timed(self, what, fn, *args):
        t = time.perf_counter()
        out = fn(*args)
        self.seconds[what] += time.perf_counter() - t
        return out
