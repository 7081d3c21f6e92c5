import csv
import json

import numpy as np
import pytest

from semantic_registration.core.assess import assess
from semantic_registration.core.controlpoints import ControlPoint
from semantic_registration.core.estimate import fit_transform
from semantic_registration.core.report import write_reports
from semantic_registration.core.transform import Affine


def _points(shift=(0.0, 0.0)):
    rng = np.random.default_rng(4)
    pts = []
    for i in range(15):
        sx, sy = 250000 + rng.uniform(0, 80), 2650000 + rng.uniform(0, 60)
        pts.append(ControlPoint(f"G{i}", sx, sy, sx + 0.5 + shift[0] * (i == 4), sy - 0.2,
                                True, "check" if i % 3 == 2 else "control"))
    return pts


def test_residuals_and_rmse_per_role():
    pts = _points()
    rows, s = assess(Affine(1, 0, 0, 1, 0.53, -0.2), pts)
    assert s["control"]["n"] == 10 and s["check"]["n"] == 5
    assert s["check"]["rmse_x"] == pytest.approx(0.03) and s["check"]["rmse_y"] == \
        pytest.approx(0.0, abs=1e-9)
    assert s["check"]["share_under_5cm"] == 1.0
    assert rows[0]["dx"] == pytest.approx(0.03)


def test_disabled_points_are_left_out():
    pts = _points()
    pts[0].enabled = False
    _, s = assess(Affine(1, 0, 0, 1, 0.5, -0.2), pts)
    assert s["n_enabled"] == 14 and s["control"]["n"] == 9


def test_leave_one_out_on_fitted_points_exposes_a_blunder():
    pts = _points(shift=(0.3, 0.0))
    ctrl = [p for p in pts if p.role == "control"]
    t = fit_transform([[p.src_x, p.src_y] for p in ctrl], [[p.dst_x, p.dst_y] for p in ctrl])
    rows, s = assess(t.transform, pts, fitted_on_points=True)
    worst = max((r for r in rows if r["role"] == "control"), key=lambda r: abs(r["loo_dx"]))
    assert worst["gcp_id"] == "G4" and abs(worst["loo_dx"]) > abs(worst["dx"])
    assert s["control_leave_one_out"]["rmse_2d"] > s["control"]["rmse_2d"]


def test_reports_are_written(tmp_path):
    rows, s = assess(Affine(1, 0, 0, 1, 0.56, -0.2), _points())
    write_reports(rows, s, tmp_path / "r.json", tmp_path / "r.csv", tmp_path / "r.html",
                  "Demo", {"transform": "t.json"})
    assert json.loads((tmp_path / "r.json").read_text())["summary"]["check"]["n"] == 5
    with open(tmp_path / "r.csv") as fh:
        assert [r["gcp_id"] for r in csv.DictReader(fh)] == [p.gcp_id for p in _points()]
    page = (tmp_path / "r.html").read_text()
    assert page.count("<svg") == 2 and "G14" in page and "rmse_2d" in page
