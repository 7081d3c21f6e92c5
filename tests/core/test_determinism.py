"""The same inputs give the same registration: matching (ONNX detector and matcher, the
alignment's RANSAC) and filtering (RANSAC) twice on one scene, with the global random states of
OpenCV and numpy disturbed in between, give identical matches, kept sets and transforms."""
import cv2
import numpy as np

from semantic_registration.core.filter import filter_matches
from semantic_registration.core.match import match_features
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.tests.core.match_scenes import make_pair


def _register(p):
    m, s = match_features(p["ortho"], p["intensity"], reference_semantic=p["ortho_semantic"],
                          target_semantic=p["intensity_semantic"])
    return m, s, filter_matches(m, max_offset=3.0, threshold=0.2)


def test_matching_and_filtering_are_repeatable(tmp_path):
    p = make_pair(str(tmp_path), SceneParams.test(seed=3))
    m1, s1, r1 = _register(p)
    cv2.setRNGSeed(12345)           # a run must not depend on what ran before it
    cv2.randu(np.zeros((100, 100)), 0, 1)
    np.random.seed(54321)
    m2, s2, r2 = _register(p)
    assert len(m1) >= 400 and r1.counts["kept"] >= 400
    assert np.array_equal(m1.src, m2.src) and np.array_equal(m1.dst, m2.dst)
    assert np.array_equal(m1.src_class, m2.src_class) and np.array_equal(m1.score, m2.score)
    assert s1["rotation_deg"] == s2["rotation_deg"]
    assert np.array_equal(r1.kept, r2.kept) and r1.reason == r2.reason
    t1, t2 = r1.transform, r2.transform
    assert [t1.a, t1.b, t1.c, t1.d, t1.e, t1.f] == [t2.a, t2.b, t2.c, t2.d, t2.e, t2.f]
