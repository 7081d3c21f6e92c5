import json

import numpy as np
import pytest

from semantic_registration.core.errors import InputError
from semantic_registration.core.transform import (Affine, read_transform_json,
                                                  write_transform_json)


def test_similarity_rotates_and_scales_about_its_point():
    t = Affine.similarity(2.0, 90.0, 1.0, 0.0, about=(10.0, 10.0))
    x, y = t.apply([11.0, 10.0], [10.0, 10.0])
    assert np.allclose(x, [11.0, 11.0]) and np.allclose(y, [12.0, 10.0])


def test_inverse_and_compose_give_identity_in_absolute_coordinates():
    t = Affine.similarity(1.003, 2.5, 0.8, -0.4, about=(250040.0, 2650032.0))
    ident = t.inverse().compose(t)
    x, y = ident.apply(250123.456, 2650001.234)
    assert abs(x - 250123.456) < 1e-6 and abs(y - 2650001.234) < 1e-6


def test_decompose_recovers_scale_rotation():
    d = Affine.similarity(1.002, -3.0).decompose()
    assert d["scale_x"] == pytest.approx(1.002) and d["scale_y"] == pytest.approx(1.002)
    assert d["rotation_deg"] == pytest.approx(-3.0) and d["shear"] == pytest.approx(0.0, abs=1e-12)


def test_json_round_trip(tmp_path):
    t = Affine(1.001, 0.002, -0.003, 0.999, 12.5, -7.25)
    write_transform_json(tmp_path / "t.json", t, "EPSG:3826", note="x")
    back, crs, doc = read_transform_json(tmp_path / "t.json")
    assert back == t and crs == "EPSG:3826" and doc["note"] == "x"
    assert doc["direction"] == "pointcloud_to_reference"


def test_json_missing_keys_is_a_clear_error(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"type": "affine", "a": 1, "b": 0}))
    with pytest.raises(InputError, match=r"bad.json lacks the keys c, d, e, f, crs, direction"):
        read_transform_json(path)
