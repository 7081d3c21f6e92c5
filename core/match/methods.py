"""The matching methods, by the names the API and the Processing algorithm use."""
from ..errors import InputError
from .features import SiftFlann
from .onnx_models import OnnxMethod, shipped_pair

METHODS = ("xfeat_lighterglue", "aliked_lightglue", "sift_flann", "rootsift_flann",
           "custom_onnx")
PRESETS = {"xfeat_lighterglue": "fast", "aliked_lightglue": "accurate"}
LEARNED_KEYPOINTS = 1536   # of the 2048 the shipped detectors give: the matcher then takes
                           # ~40 % less time, for ~15 % fewer matches
SIFT_KEYPOINTS = 4096
CONCURRENT_DETECTIONS = {"xfeat_lighterglue": 2}   # a window pair's two images at once (an
                           # XFeat detection at 1024² needs 0.3 GB; ALIKED's 1.8-4 GB: one)


def make_method(name, detector_model=None, matcher_model=None, threads=None, max_keypoints=None):
    """A method object with detect(image) and pair(f0, f1) (see features.py).

    max_keypoints: the strongest keypoints kept per image (None: the method's default).
    """
    if name in ("sift_flann", "rootsift_flann"):
        return SiftFlann(root=name == "rootsift_flann",
                         max_keypoints=max_keypoints or SIFT_KEYPOINTS)
    max_keypoints = max_keypoints or LEARNED_KEYPOINTS
    if name in PRESETS:
        return OnnxMethod(name, *shipped_pair(PRESETS[name]), threads=threads,
                          max_keypoints=max_keypoints,
                          concurrent=CONCURRENT_DETECTIONS.get(name, 1))
    if name == "custom_onnx":
        if not detector_model or not matcher_model:
            raise InputError("method custom_onnx needs a detector and a matcher ONNX file; "
                             "their contract is in core/match/onnx_models.py")
        return OnnxMethod(name, detector_model, matcher_model, threads=threads,
                          max_keypoints=max_keypoints)
    raise InputError(f"unknown matching method {name!r}; choose one of {', '.join(METHODS)}")
