"""Learned keypoint detectors and matchers run with onnxruntime (no PyTorch at run time).

The plugin ships two pairs in `models/` (checked against `models/manifest.json` on load):
XFeat + LighterGlue (`xfeat_lighterglue`, fast) and ALIKED-n16 + LightGlue
(`aliked_lightglue`, accurate). `custom_onnx` runs your own pair of files under this contract.

Detector file (contract kp-detector/1)
--------------------------------------
input   image        float32 [1, C, H, W]   C = 1 (grey) or 3 (RGB), values in [0, 1].
                                             H, W may be fixed or dynamic; the plugin pads the
                                             image at the bottom/right to a multiple of
                                             `input_stride` (at least 64 px).
outputs keypoints    float32 [1, N, 2]      (x, y) pixels of the input tensor, integer = pixel
                                             centre (int64 accepted).
        scores       float32 [1, N]         higher is better; entries <= 0 are padding and
                                             are dropped (so N may be a fixed top-K).
        descriptors  float32 [1, N, D]      one descriptor per keypoint.

Matcher file (contract kp-matcher/1)
------------------------------------
inputs  kpts0, kpts1 float32 [1, M, 2], [1, N, 2]
                     normalised as LightGlue does: k' = (k - [w, h]/2) / (max(w, h)/2),
                     (w, h) the size of the detector's input tensor; pixel keypoints instead
                     when the metadata says kpts_normalization = "in_model" (then the optional
                     inputs image_size0, image_size1 float32 [1, 2] = (w, h) are fed too).
        desc0, desc1 float32 [1, M, D], [1, N, D]   as the detector gave them.
        scores0, scores1 float32 [1, M], [1, N]     optional (SuperGlue-type matchers).
outputs, one of two forms:
        compact      matches0 int64 [K, 2] (index in image 0, index in image 1), mutual,
                     and mscores0 float32 [K] in [0, 1];
        dense        matches0 int64 [1, M] (index in image 1, -1 = unmatched) and
                     matching_scores0 float32 [1, M] (SuperGlue style).
The matcher is never called with M or N = 0. Image 0 is the target (point-cloud raster),
image 1 the reference (ortho); M and N may differ.

Metadata (optional, `metadata_props`, values JSON): kp_interface, feature_type (detector and
matcher must agree when both give it), input_channels, input_stride (default 32),
descriptor_dim, kpts_normalization ("lightglue" default | "in_model"), license, source.
A file that breaks the contract raises ModelError naming the file, what it has and what is
expected. One session per file (and thread count) is kept and reused across windows and runs;
the options come from `session_config` in models/manifest.json (denormals as zero, idle
threads sleep rather than spin).
"""
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..errors import InputError, ModelError
from .. import threads as stage_threads
from ..threads import in_order
from .features import NO_PAIRS, Features

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
MANIFEST = MODELS_DIR / "manifest.json"
DETECTOR_INPUTS = {"image": 4}
DETECTOR_OUTPUTS = {"keypoints": 3, "scores": 2, "descriptors": 3}
MATCHER_INPUTS = {"kpts0": 3, "kpts1": 3, "desc0": 3, "desc1": 3}
MATCHER_OPTIONAL = {"scores0": 2, "scores1": 2, "image_size0": 2, "image_size1": 2}
MATCHER_OUTPUTS = {"compact": {"matches0": 2, "mscores0": 1},
                   "dense": {"matches0": 2, "matching_scores0": 2}}
EXPECT_DETECTOR = ("input image [1,C,H,W] float in [0,1]; outputs keypoints [1,N,2], "
                   "scores [1,N], descriptors [1,N,D]")
EXPECT_MATCHER = ("inputs kpts0, kpts1 [1,M,2]/[1,N,2], desc0, desc1 [1,M,D]/[1,N,D] "
                  "(optional scores0/1, image_size0/1); outputs matches0 [K,2] + mscores0 [K], "
                  "or matches0 [1,M] + matching_scores0 [1,M]")
_SESSIONS = {}
_HASHES = {}


def load_session(path, role, threads=None):
    """The (cached) InferenceSession of a model file; ModelError when ORT cannot load it.
    threads: intra-op threads, by default the stages' own count (core/threads.py: one in a
    worker of a local Dask cluster, which has a worker per core)."""
    try:
        import onnxruntime as ort  # lazy: only the learned methods need it
    except ImportError:
        raise InputError(f"the {role} model needs the onnxruntime package; install it in the "
                         "plugin's Python environment (Plugins › Semantic Registration › "
                         "Install Python packages…)") from None

    threads = threads or stage_threads.THREADS
    path = os.path.realpath(path)
    if not os.path.isfile(path):
        raise ModelError(f"{role} model {path} does not exist")
    stat = os.stat(path)
    key = (path, stat.st_mtime_ns, stat.st_size, threads)
    if key not in _SESSIONS:
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.log_severity_level = 3      # errors only: exports warn about unused nodes
        for name, value in _manifest().get("session_config", {}).items():
            options.add_session_config_entry(name, value)
        try:
            _SESSIONS[key] = ort.InferenceSession(path, options,
                                                  providers=["CPUExecutionProvider"])
        except Exception as exc:  # ORT raises its own classes for every load failure
            raise ModelError(f"{role} model {path} cannot be loaded by onnxruntime "
                             f"{ort.__version__} ({exc})") from None
    return _SESSIONS[key]


def _manifest():
    try:
        return json.loads(MANIFEST.read_text())
    except (OSError, ValueError):
        return {}


def shipped_pair(preset):
    """(detector path, matcher path) of a preset of models/manifest.json, each checked
    against its sha256."""
    doc = _manifest()
    if preset not in doc.get("presets", {}):
        raise ModelError(f"the model manifest {MANIFEST} lacks the preset {preset!r}; "
                         "reinstall the plugin")
    return tuple(shipped_file(doc["presets"][preset][role], role)
                 for role in ("detector", "matcher"))


def shipped_file(name, role):
    """Path of the model `name` of models/manifest.json, checked against its sha256."""
    entries = {m["name"]: m for m in _manifest().get("models", [])}
    if name not in entries:
        raise ModelError(f"the model manifest {MANIFEST} lacks the {role} model {name!r}; "
                         "reinstall the plugin")
    path = MODELS_DIR / entries[name]["file"]
    if not path.is_file():
        raise ModelError(f"shipped {role} model {path} is missing; reinstall the plugin")
    if _sha256(path) != entries[name]["sha256"]:
        raise ModelError(f"shipped {role} model {path} does not match its sha256 in "
                         f"{MANIFEST}; the file is damaged or was replaced, reinstall "
                         "the plugin")
    return str(path)


def _sha256(path):
    """Hex digest, computed once per file version (the big matcher takes a tenth of a second)."""
    stat = os.stat(path)
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key not in _HASHES:
        digest = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
        _HASHES[key] = digest.hexdigest()
    return _HASHES[key]


def _metadata(session):
    out = {}
    for key, value in session.get_modelmeta().custom_metadata_map.items():
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    return out


def _describe(args):
    return ", ".join(f"{a.name} {a.shape}" for a in args) or "none"


def _check_io(session, path, role, inputs, outputs, optional, expected):
    """Names and ranks against the contract; returns {name: shape} of inputs and outputs."""
    have_in = {a.name: a.shape for a in session.get_inputs()}
    have_out = {a.name: a.shape for a in session.get_outputs()}
    problems = [f"no input {n!r}" for n in inputs if n not in have_in]
    problems += [f"no output {n!r}" for n in outputs if n not in have_out]
    problems += [f"input {n!r} we cannot feed" for n in have_in
                 if n not in inputs and n not in optional]
    for name, rank in {**inputs, **optional, **outputs}.items():
        shape = have_in.get(name, have_out.get(name))
        if shape is not None and len(shape) != rank:
            problems.append(f"{name!r} has rank {len(shape)}, expected {rank}")
    if problems:
        raise ModelError(f"{role} model {path} does not follow the contract: "
                         f"{'; '.join(problems)}. It has inputs {_describe(session.get_inputs())}"
                         f" and outputs {_describe(session.get_outputs())}; expected "
                         f"{expected}")
    return have_in, have_out


class OnnxDetector:
    def __init__(self, path, threads=None, max_keypoints=None):
        self.path, self.max_keypoints = path, max_keypoints
        self.session = load_session(path, "detector", threads)
        inputs, outputs = _check_io(self.session, path, "detector", DETECTOR_INPUTS,
                                    DETECTOR_OUTPUTS, {}, EXPECT_DETECTOR)
        self.meta = _metadata(self.session)
        channels = inputs["image"][1]
        self.channels = channels if isinstance(channels, int) else \
            int(self.meta.get("input_channels", 3))
        if self.channels not in (1, 3):
            raise ModelError(f"detector model {path} takes {self.channels} channels; "
                             "expected 1 (grey) or 3 (RGB)")
        self.stride = int(self.meta.get("input_stride", 32))
        dim = outputs["descriptors"][2]
        self.dim = dim if isinstance(dim, int) else self.meta.get("descriptor_dim")

    def detect(self, image):
        h, w = image.shape
        th, tw = (max(64, -(-n // self.stride) * self.stride) for n in (h, w))
        tensor = np.zeros((1, self.channels, th, tw), np.float32)
        tensor[0, :, :h, :w] = image.astype(np.float32) / 255.0
        try:
            kp, score, desc = self.session.run(list(DETECTOR_OUTPUTS), {"image": tensor})
        except Exception as exc:
            raise ModelError(f"detector model {self.path} failed on a {tw}×{th} image "
                             f"({exc})") from None
        kp, score, desc = kp[0].astype(np.float32), score[0], desc[0]
        keep = np.flatnonzero((score > 0) & (kp[:, 0] >= 0) & (kp[:, 1] >= 0) &
                              (kp[:, 0] <= w - 1) & (kp[:, 1] <= h - 1))
        if self.max_keypoints and len(keep) > self.max_keypoints:
            keep = keep[np.argsort(-score[keep], kind="stable")[:self.max_keypoints]]
        return Features(kp[keep], np.ascontiguousarray(desc[keep], np.float32), score[keep],
                        (tw, th))


class OnnxMatcher:
    def __init__(self, path, threads=None):
        self.path = path
        self.session = load_session(path, "matcher", threads)
        names = {o.name for o in self.session.get_outputs()}
        dense = "matching_scores0" in names and "mscores0" not in names
        self.form = "dense" if dense else "compact"
        outputs = MATCHER_OUTPUTS[self.form]
        inputs, _ = _check_io(self.session, path, "matcher", MATCHER_INPUTS, outputs,
                              MATCHER_OPTIONAL, EXPECT_MATCHER)
        self.score_name = list(outputs)[1]
        self.inputs = set(inputs)
        self.meta = _metadata(self.session)
        dim = inputs["desc0"][2]
        self.dim = dim if isinstance(dim, int) else self.meta.get("descriptor_dim")
        self.pixels = self.meta.get("kpts_normalization", "lightglue") == "in_model"

    def pair(self, f0, f1):
        """Indices of matched keypoints in f0 and f1, and the matcher's scores."""
        if len(f0) == 0 or len(f1) == 0:
            return NO_PAIRS
        feed = {}
        for k, f in (("0", f0), ("1", f1)):
            feed["kpts" + k] = (f.xy if self.pixels else _normalise(f.xy, f.size))[None]
            feed["desc" + k] = f.desc[None]
            feed["scores" + k] = f.score.astype(np.float32)[None]
            feed["image_size" + k] = np.array([f.size], np.float32)
        feed = {k: np.ascontiguousarray(v, np.float32) for k, v in feed.items()
                if k in self.inputs}
        try:
            matches, score = self.session.run(["matches0", self.score_name], feed)
        except Exception as exc:
            raise ModelError(f"matcher model {self.path} failed on {len(f0)} × {len(f1)} "
                             f"keypoints ({exc})") from None
        if self.form == "compact":
            matches = matches.reshape(-1, 2).astype(int)
            return matches[:, 0], matches[:, 1], score.reshape(-1).astype(np.float32)
        target = matches.reshape(-1).astype(int)
        hit = (target >= 0) & (target < len(f1))
        return np.flatnonzero(hit), target[hit], score.reshape(-1)[hit].astype(np.float32)


def _normalise(xy, size):
    w, h = size
    return (xy - np.array([w / 2.0, h / 2.0], np.float32)) / (max(w, h) / 2.0)


class OnnxMethod:
    """A detector + matcher pair of ONNX files.

    concurrent: images detect_many runs at once, each on threads // concurrent onnxruntime
    threads (a second, cached session of the detector file). An XFeat detection spreads badly
    over two threads (about 0.10 s on two, 0.14 s on one at 1024²), so a window pair's two
    detections on one thread each take 0.14 s instead of 0.20 s; each run holds its own
    buffers, so this is for light detectors only.
    """
    rotation_invariant = False

    def __init__(self, name, detector_path, matcher_path, threads=None, max_keypoints=None,
                 concurrent=1):
        self.name = name
        threads = threads or stage_threads.THREADS
        self.detector = OnnxDetector(detector_path, threads, max_keypoints)
        self.matcher = OnnxMatcher(matcher_path, threads)
        _check_pair(self.detector, self.matcher)
        self.concurrent = max(1, min(int(concurrent), threads))
        self._each = OnnxDetector(detector_path, threads // self.concurrent, max_keypoints) \
            if self.concurrent > 1 else None

    def detect(self, image):
        return self.detector.detect(image)

    def detect_many(self, images):
        """Features of each image, in order; `concurrent` detections at a time."""
        if self._each is None or len(images) < 2:
            return [self.detector.detect(image) for image in images]
        return list(in_order(self._each.detect, images, self.concurrent, "semreg-detect"))

    def pair(self, f0, f1):
        return self.matcher.pair(f0, f1)


def _check_pair(detector, matcher):
    kinds = detector.meta.get("feature_type"), matcher.meta.get("feature_type")
    if None not in kinds and kinds[0] != kinds[1]:
        raise ModelError(f"detector {detector.path} makes {kinds[0]!r} features but matcher "
                         f"{matcher.path} was trained on {kinds[1]!r}; use a matching pair")
    if detector.dim and matcher.dim and int(detector.dim) != int(matcher.dim):
        raise ModelError(f"detector {detector.path} gives {detector.dim}-D descriptors but "
                         f"matcher {matcher.path} takes {matcher.dim}-D; use a matching pair")
