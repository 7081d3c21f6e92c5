"""The ONNX side of matching: shipped models load with onnxruntime alone and match, custom
files work in both output forms, and files that break the contract fail with a clear error."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from semantic_registration.core.errors import InputError, ModelError
from semantic_registration.core.match import match_features, onnx_models
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.tests.core.match_scenes import errors, make_pair

DATA = Path(__file__).resolve().parents[1] / "data"
MODELS = onnx_models.MODELS_DIR
FAST = dict(cell_size=0.08, window=512, max_rotation=3.0)   # a quick, coarse run (≤ 2° scene)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return make_pair(str(tmp_path_factory.mktemp("pair")), SceneParams.test(seed=4))


def _match(p, **kw):
    return match_features(p["ortho"], p["intensity"], reference_semantic=p["ortho_semantic"],
                          target_semantic=p["intensity_semantic"], **kw)


def _share_correct(m, p, cells=2):
    return float((errors(m, p["truth_affine"]) <= cells * FAST["cell_size"]).mean())


@pytest.mark.parametrize("method", ["xfeat_lighterglue",
                                    pytest.param("aliked_lightglue", marks=pytest.mark.slow)])
def test_shipped_models_match_a_synthetic_pair(pair, method):
    m, s = _match(pair, method=method, **FAST)
    assert len(m) >= 100 and _share_correct(m, pair) >= 0.7 and s["aligned"]


def test_shipped_models_run_without_torch():
    code = ("import sys\n"
            "from semantic_registration.core.match.methods import make_method\n"
            "import numpy as np\n"
            "m = make_method('xfeat_lighterglue')\n"
            "f = m.detect(np.zeros((64, 96), np.uint8))\n"
            "print('torch' in sys.modules, f.size)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "(96,", "64)"]


def test_the_fast_preset_detects_a_window_pair_at_once_with_the_same_features():
    import numpy as np

    from semantic_registration.core.match.methods import make_method

    rng = np.random.default_rng(3)
    images = []
    for _ in range(2):
        image = np.zeros((320, 384), np.uint8)
        for y, x in rng.integers(0, 300, (25, 2)):
            image[y:y + 18, x:x + 40] = rng.choice([150, 200, 255])
        images.append(image)
    method = make_method("xfeat_lighterglue")
    assert method.concurrent == 2
    both = method.detect_many(images)       # two detections at once, one thread each
    for f, image in zip(both, images):
        one = method.detect(image)          # alone, on two threads
        assert len(f) > 50 and f.size == one.size
        for a, b in ((f.xy, one.xy), (f.desc, one.desc), (f.score, one.score)):
            assert np.array_equal(a, b)


def test_custom_onnx_in_compact_and_dense_forms(pair):
    shipped = _match(pair, method="custom_onnx", detector_model=str(MODELS / "xfeat_detector.onnx"),
                     matcher_model=str(MODELS / "xfeat_lighterglue.onnx"), **FAST)[0]
    dense = _match(pair, method="custom_onnx", detector_model=str(MODELS / "xfeat_detector.onnx"),
                   matcher_model=str(DATA / "mnn_dense_matcher.onnx"), **FAST)[0]
    for m in (shipped, dense):
        assert len(m) >= 100 and _share_correct(m, pair) >= 0.7
        assert set(m.method) == {"custom_onnx"}


def test_a_file_with_the_wrong_io_names_the_file_and_the_contract(pair):
    wrong = str(DATA / "wrong_io.onnx")
    with pytest.raises(ModelError) as exc:
        _match(pair, method="custom_onnx", detector_model=wrong,
               matcher_model=str(MODELS / "xfeat_lighterglue.onnx"), **FAST)
    text = str(exc.value)
    assert wrong in text and "no input 'image'" in text and "no output 'keypoints'" in text
    assert "It has inputs img [1, 3, 'H', 'W']" in text and "descriptors [1,N,D]" in text
    with pytest.raises(ModelError, match="matcher model .*no input 'kpts0'.*matches0"):
        _match(pair, method="custom_onnx", detector_model=str(MODELS / "xfeat_detector.onnx"),
               matcher_model=wrong, **FAST)


def test_a_detector_and_matcher_that_do_not_belong_together_are_refused(pair):
    with pytest.raises(ModelError, match="aliked-n16.*xfeat"):
        _match(pair, method="custom_onnx",
               detector_model=str(MODELS / "aliked_n16_detector.onnx"),
               matcher_model=str(MODELS / "xfeat_lighterglue.onnx"), **FAST)
    with pytest.raises(InputError, match="needs a detector and a matcher"):
        _match(pair, method="custom_onnx", **FAST)


def test_a_shipped_file_that_differs_from_the_manifest_is_refused(tmp_path, monkeypatch):
    folder = tmp_path / "models"
    folder.mkdir()
    doc = json.loads((MODELS / "manifest.json").read_text())
    for entry in doc["models"]:
        if entry["name"] in ("xfeat", "xfeat-lighterglue"):
            shutil.copy(MODELS / entry["file"], folder / entry["file"])
    (folder / "xfeat_detector.onnx").write_bytes(b"not a model")
    (folder / "manifest.json").write_text(json.dumps(doc))
    monkeypatch.setattr(onnx_models, "MODELS_DIR", folder)
    monkeypatch.setattr(onnx_models, "MANIFEST", folder / "manifest.json")
    with pytest.raises(ModelError, match="xfeat_detector.onnx does not match its sha256"):
        onnx_models.shipped_pair("fast")


def test_sessions_run_on_the_stages_thread_count(monkeypatch):
    """A worker of a local Dask cluster has one core (engine._one_thread sets the stages'
    count to 1): its onnxruntime sessions then run one thread too, not two beside another
    worker's two; elsewhere they take both cores."""
    from semantic_registration.core import threads
    from semantic_registration.core.match.methods import make_method

    for count in (1, 2):
        monkeypatch.setattr(threads, "THREADS", count)
        method = make_method("xfeat_lighterglue")
        for session in (method.detector.session, method.matcher.session):
            assert session.get_session_options().intra_op_num_threads == count
