"""The shipped markings network (models/markings_unet.onnx) through core.segment.learned."""
import numpy as np
import onnx
import pytest

from semantic_registration.core.classes import BY_NAME
from semantic_registration.core.errors import InputError, ModelError
from semantic_registration.core.raster_io import open_raster
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.match.onnx_models import shipped_file
from semantic_registration.core.segment.learned import SHIPPED, MarkingsModel, model_input
from semantic_registration.core.synthetic.scene import generate_scene, random_scene_params
from semantic_registration.core.synthetic.truth import UNCLASSED, truth_raster

from .test_segment_onnx import DATA


@pytest.fixture(scope="module")
def net():
    return MarkingsModel()


def test_the_shipped_network_reads_as_a_markings_network(net):
    assert net.cell == 0.05
    scores = net.scores(np.zeros((5, 40, 72), np.float32))     # not a multiple of 16
    assert scores.shape == (14, 40, 72)
    np.testing.assert_allclose(scores.sum(axis=0), 1.0, rtol=1e-5)


def test_its_input_does_not_depend_on_the_sensors_scale():
    rng = np.random.default_rng(0)
    planes = rng.uniform(40, 900, (1, 30, 30)).astype(np.float32)
    valid = rng.random((30, 30)) > 0.1
    eight_bit = model_input(planes, valid, 200.0, "intensity")
    sixteen_bit = model_input(planes * 256, valid, 200.0 * 256, "intensity")
    assert np.abs(eight_bit - sixteen_bit).max() < 0.03
    assert (eight_bit[3] == valid).all() and (eight_bit[4] == 1).all()
    assert (eight_bit[:3, ~valid] == 0).all()


@pytest.mark.parametrize("edit, message", [
    ({"semreg_model": "something-else"}, "is not a markings network"),
    ({"classes": '["straight_arrow"]'}, "labels the classes"),
    ({"cell": "five"}, "does not say its cell"),
])
def test_networks_with_other_metadata_are_refused(edit, message, tmp_path):
    model = onnx.load(shipped_file(SHIPPED, "segmentation"))
    for entry in model.metadata_props:
        if entry.key in edit:
            entry.value = edit[entry.key]
    path = tmp_path / "edited.onnx"
    onnx.save(model, str(path))
    with pytest.raises(ModelError, match=message) as err:
        MarkingsModel(path)
    assert str(path) in str(err.value)


def test_other_models_and_missing_files_are_refused(tmp_path):
    with pytest.raises(ModelError, match="is not a markings network"):
        MarkingsModel(DATA / "yolo11n_seg.onnx")
    with pytest.raises(InputError, match="does not exist"):
        MarkingsModel(tmp_path / "none.onnx")


@pytest.fixture(scope="module")
def unseen_scene(tmp_path_factory):
    """A randomized scene of a seed the network never trained on (training: 5000 and up)."""
    folder = tmp_path_factory.mktemp("learned")
    from semantic_registration.core.rasterize import rasterize_pointcloud

    paths = generate_scene(str(folder), random_scene_params(104, cell=0.05, density=1500))
    paths["intensity"] = str(folder / "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"])
    return folder, paths


@pytest.mark.parametrize("sensor", ["ortho", "intensity"])
def test_it_finds_the_markings_of_a_scene_it_never_saw(unseen_scene, sensor, tmp_path):
    folder, paths = unseen_scene
    out = tmp_path / "sem.tif"
    summary = segment_markings(paths[sensor], str(out), str(tmp_path / "m.gpkg"),
                               method="learned", sensor=sensor)
    assert summary["method"] == "learned" and summary["markings"] > 5
    pred = open_raster(str(out)).ReadAsArray()
    from semantic_registration.core.raster_io import raster_grid
    truth, hidden, _, _ = truth_raster(str(folder), raster_grid(str(out)), sensor)
    seen = np.ones(truth.shape, bool) if hidden is None else ~hidden
    paint = (truth > 0) & (truth != UNCLASSED) & seen
    found = (pred > 0) & seen
    assert (paint & found).sum() / paint.sum() > 0.6         # paint found
    assert (found & (truth == 0)).sum() / paint.sum() < 0.3   # little found that is none
    same = (pred == truth) & paint
    assert same.sum() / paint.sum() > 0.5                     # and mostly of its class
    crossing = BY_NAME["pedestrian_crossing"].id
    if ((truth == crossing) & seen).sum() > 200:
        t, p = (truth == crossing) & seen, (pred == crossing) & seen
        assert (t & p).sum() / (t | p).sum() > 0.6


def test_windows_agree_across_their_seams(unseen_scene, tmp_path):
    _, paths = unseen_scene
    whole, tiled = tmp_path / "whole.tif", tmp_path / "tiled.tif"
    segment_markings(paths["ortho"], str(whole), method="learned")
    segment_markings(paths["ortho"], str(tiled), method="learned", tile=400, overlap=240)
    a, b = (open_raster(str(p)).ReadAsArray() for p in (whole, tiled))
    marked = (a > 0) | (b > 0)
    # 0.95 with these 6 m halos; 0.83 in 160 px windows without any
    assert (a[marked] == b[marked]).mean() > 0.92
