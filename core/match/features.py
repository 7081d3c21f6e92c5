"""Keypoints of one image, and the paper's hand-crafted baselines: SIFT or RootSIFT
descriptors, FLANN two-nearest-neighbour search and Lowe's ratio test.

Every method has the same two calls, `detect(image) -> Features` and
`pair(f0, f1) -> (i0, i1, score)`, so a window's reference features can be reused while the
target is tried at several rotations.
"""
from dataclasses import dataclass

import cv2
import numpy as np

NO_PAIRS = (np.zeros(0, int), np.zeros(0, int), np.zeros(0, np.float32))


@dataclass
class Features:
    xy: np.ndarray       # (n, 2) image pixels, OpenCV convention (integer = pixel centre)
    desc: np.ndarray     # (n, d) float32
    score: np.ndarray    # (n,) detection score
    size: tuple          # (width, height) of the image the detector saw

    def __len__(self):
        return len(self.xy)


class SiftFlann:
    """SIFT (or RootSIFT: L1-normalised, square-rooted) + FLANN kNN + Lowe's ratio test.

    Score of a match: 1 − d1/d2, the ratio test's margin (0..1, higher is better).
    """
    rotation_invariant = True

    def __init__(self, root=False, ratio=0.8, max_keypoints=4096):
        self.name = "rootsift_flann" if root else "sift_flann"
        self.root, self.ratio = root, ratio
        self._sift = cv2.SIFT_create(nfeatures=max_keypoints)

    def detect(self, image):
        h, w = image.shape
        points, desc = self._sift.detectAndCompute(image, None)
        if desc is None or not points:
            return Features(np.zeros((0, 2), np.float32), np.zeros((0, 128), np.float32),
                            np.zeros(0, np.float32), (w, h))
        if self.root:
            desc = np.sqrt(desc / (np.abs(desc).sum(axis=1, keepdims=True) + 1e-7))
        return Features(np.array([p.pt for p in points], np.float32),
                        np.ascontiguousarray(desc, np.float32),
                        np.array([p.response for p in points], np.float32), (w, h))

    def detect_many(self, images):
        """Features of each image, in order (OpenCV's SIFT threads inside each)."""
        return [self.detect(image) for image in images]

    def pair(self, f0, f1):
        if len(f0) < 2 or len(f1) < 2:
            return NO_PAIRS
        flann = cv2.FlannBasedMatcher({"algorithm": 1, "trees": 5}, {"checks": 64})
        knn = flann.knnMatch(f0.desc, f1.desc, k=2)
        best = [(m.queryIdx, m.trainIdx, m.distance / max(n.distance, 1e-9))
                for m, n in (k for k in knn if len(k) == 2) if m.distance < self.ratio * n.distance]
        if not best:
            return NO_PAIRS
        i0, i1, ratio = (np.array(v) for v in zip(*best))
        return i0.astype(int), i1.astype(int), (1.0 - ratio).astype(np.float32)
