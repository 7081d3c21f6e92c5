"""The registration dock driven offscreen: inputs, background stage runs, layers, summary."""
import os

import numpy as np
import pytest
from qgis.core import Qgis

from semantic_registration.core.assess import assess
from semantic_registration.core.classes import CLASSES
from semantic_registration.core.controlpoints import read_gpkg
from semantic_registration.core.estimate import fit_transform
from semantic_registration.core.match.refine import refine_fit
from semantic_registration.core.matches import read_matches
from semantic_registration.core.raster_io import raster_grid
from semantic_registration.core.transform import read_transform_json
from semantic_registration.ui import stages
from semantic_registration.ui.layers import group_layers, run_group
from semantic_registration.ui.summary import folder_summary


def test_parameters_from_widgets(dock, test_scene, tmp_path):
    p = dock.parameters()
    assert p["ortho"] == test_scene["ortho"]
    assert p["pointclouds"] == [test_scene["pointcloud"]]
    assert p["output_folder"] == str(tmp_path / "run")
    assert p["preset"] == "fast" and p["cell_size"] is None and p["control_points"] is None
    assert p["segmentation"] == "classical"


def test_the_markings_method_reaches_both_segmentations_and_the_full_run(dock):
    choices = [dock.segmentation.itemData(i) for i in range(dock.segmentation.count())]
    assert choices == ["classical", "learned"]      # onnx needs model files: not offered
    dock.segmentation.setCurrentIndex(choices.index("learned"))
    p = dock.parameters()
    segment = stages.stage_steps("segment", p)
    assert [s.params["METHOD"] for s in segment] == [2, 2]
    assert stages.stage_steps("all", p)[0].params["SEGMENTATION"] == 2


def test_rasterize_stage_in_background(dock, wait, tmp_path):
    assert dock.run_stage("rasterize")
    assert dock.runner.is_running() and dock.cancel_button.isEnabled()
    ok, message = wait(dock.runner)
    assert ok, message
    group = run_group(str(tmp_path / "run"))
    layers = group_layers(group)
    assert list(layers) == ["Intensity (point cloud)"]
    assert layers["Intensity (point cloud)"].bandCount() == 2
    s = dock.summary()
    assert s["intensity"]["width"] > 0
    assert "Intensity" in dock.summary_label.text()
    assert dock.progress.value() == 100


def test_cancel_leaves_nothing_half_written(dock, wait, tmp_path):
    folder = tmp_path / "run"
    dock.runner.progress.connect(lambda pct: dock.cancel())
    assert dock.run_stage("rasterize")
    ok, message = wait(dock.runner)
    assert (ok, message) == (False, "cancelled")
    assert "Cancelled" in dock.status.text() and not dock.cancel_button.isEnabled()
    leftovers = os.listdir(folder) if folder.exists() else []
    assert leftovers == []  # neither intensity.tif nor a .part temporary
    assert group_layers(run_group(str(folder))) == {}


def test_refuses_to_start_without_inputs(dock, qgis_iface):
    dock.output_folder.setFilePath("")
    assert not dock.run_stage("rasterize")
    assert not dock.runner.is_running()
    warnings = qgis_iface.messageBar().get_messages(Qgis.MessageLevel.Warning)
    assert "choose an output folder" in warnings[-1]
    dock.output_folder.setFilePath("/tmp")
    assert not dock.run_stage("estimate")  # nothing to estimate from
    assert "matches_kept.gpkg is missing" in \
        qgis_iface.messageBar().get_messages(Qgis.MessageLevel.Warning)[-1]


def test_settings_are_remembered(dock, qgis_iface, test_scene, tmp_path):
    from semantic_registration.ui.dock import RegistrationDock

    dock.preset.setCurrentIndex(dock.preset.findData("accurate"))
    dock.cell_size.setValue(0.05)
    dock.output_folder.setFilePath(str(tmp_path / "elsewhere"))
    dock.save_settings()
    again = RegistrationDock(qgis_iface)
    assert again.parameters()["preset"] == "accurate"
    assert again.parameters()["cell_size"] == 0.05
    assert again.parameters()["output_folder"] == str(tmp_path / "elsewhere")
    assert again.pc_files.defaultRoot() == os.path.dirname(test_scene["pointcloud"])
    again.deleteLater()
    dock.preset.setCurrentIndex(0)
    dock.cell_size.setValue(0.0)
    dock.save_settings()


def test_stages_one_by_one_fill_the_group(dock, wait, tmp_path):
    for key in ("rasterize", "segment"):
        assert dock.run_stage(key), dock.status.text()
        ok, message = wait(dock.runner)
        assert ok, message
    layers = group_layers(run_group(str(tmp_path / "run")))
    assert set(layers) == {"Intensity (point cloud)", "Ortho markings raster",
                           "Intensity markings raster", "Ortho markings",
                           "Intensity markings"}
    markings = layers["Ortho markings"]
    assert markings.renderer().type() == "categorizedSymbol"
    assert markings.renderer().classAttribute() == "class_id"
    s = dock.summary()
    assert s["ortho_markings"] == markings.featureCount() > 0
    assert s["intensity_markings"] == layers["Intensity markings"].featureCount() > 0
    assert dock._stage_buttons["segment"].text().startswith("✓")
    assert not dock._stage_buttons["filter"].text().startswith("✓")
    # rerunning a stage replaces its layers instead of piling up copies
    assert dock.run_stage("segment")
    assert wait(dock.runner)[0]
    assert len(run_group(str(tmp_path / "run")).findLayers()) == 5


def _require(key):
    if not stages.available(key):
        pytest.skip(f"{stages.ALGORITHMS[key]} is not registered by the provider yet")


def _check_chain(folder, test_scene, cp_layer):
    """The folder's files chain as the stages promise: the transform is the fit on the kept
    matches refined on the semantic rasters, the accuracy is that transform on the control
    points, and it corrects the scene's misalignment (its precision is the engine tests' job)."""
    f = stages.files(folder)
    found, _, doc = read_transform_json(f["transform"])
    kept, _ = read_matches(f["kept"])
    assert doc["refinement"]["applied"]
    chosen = "auto" if doc.get("model_selection") else doc["model"]   # as the run was asked
    refit = refine_fit(fit_transform(kept.src, kept.dst, chosen), kept,
                       f["ortho_semantic"], f["intensity_semantic"],
                       coverage=f["intensity"])[0].transform
    probe = np.array(raster_grid(test_scene["ortho"]).bounds).reshape(2, 2).mean(axis=0)
    assert np.allclose(found.apply(*probe), refit.apply(*probe), rtol=0, atol=1e-6)
    truth = read_transform_json(test_scene["truth"])[0]
    error = np.hypot(*(np.array(found.apply(*probe)) - np.array(truth.apply(*probe))))
    assert error < np.hypot(*(np.array(truth.apply(*probe)) - probe))
    points, _ = read_gpkg(cp_layer.source().split("|")[0])
    check = assess(found, points)[1]["check"]
    assert check["n"] == 5
    assert folder_summary(folder)["accuracy"]["check"]["rmse_2d"] == \
        pytest.approx(check["rmse_2d"])


@pytest.mark.slow
def test_stage_by_stage_to_the_report(dock, wait, tmp_path, cp_layer, test_scene):
    _require("match")
    dock.max_rotation.setValue(3.0)  # the scene turns by 2° at most
    dock.cp_combo.setLayer(cp_layer)
    folder = str(tmp_path / "run")
    for key in stages.STAGES:
        assert dock.run_stage(key), dock.status.text()
        ok, message = wait(dock.runner, 300)
        assert ok, message
        assert stages.done(key, folder)
    layers = group_layers(run_group(folder))
    assert {"All matches", "Kept matches", "Rejected matches", "Match residuals (×100)",
            "Control-point residuals (×100)"} <= set(layers)
    s = dock.summary()
    assert s["kept"] + s["rejected"] == s["matches"] and s["kept"] >= 6
    assert sum(s["rejected_by_reason"].values()) == s["rejected"]
    _check_chain(folder, test_scene, cp_layer)
    assert "Check RMSE" in dock.summary_label.text()
    assert "windows aligned, transform moved up to" in dock.summary_label.text()
    assert dock.report_path() == stages.files(folder)["report"]
    assert dock.report_button.isEnabled() and dock.apply_button.isEnabled()
    kept = layers["Kept matches"]
    assert kept.renderer().type() == "categorizedSymbol"
    assert {f["status"] for f in kept.getFeatures()} == {"kept"}


@pytest.mark.slow
def test_full_run_then_apply(dock, wait, tmp_path, cp_layer, test_scene, qgis_iface):
    _require("all")
    dock.max_rotation.setValue(3.0)
    dock.cp_combo.setLayer(cp_layer)
    folder = str(tmp_path / "run")
    finished, texts = [], []
    dock.run_finished.connect(finished.append)
    dock.runner.progress.connect(lambda _: texts.append(dock.status.text()))
    assert dock.run_all()
    ok, message = wait(dock.runner, 600)
    assert ok, message
    assert finished == [folder]
    # the status line named the stage at work, in pipeline order
    named = [k for k, label in stages.STAGES.items()
             if any(t.startswith(f"Register (all stages): {label} …") for t in texts)]
    assert named[:2] == ["rasterize", "segment"] and "match" in named, texts[::10]
    group = run_group(folder)
    layers = group_layers(group)
    assert set(layers) == {stages.LAYERS[k][0] for k in stages.REGISTER_LAYERS}
    # first view: the kept matches over the markings; the rest in the group, switched off
    shown = {name for name, layer in layers.items()
             if group.findLayer(layer).itemVisibilityChecked()}
    assert shown == {"Kept matches", "Ortho markings", "Intensity markings"}
    # legends list what is there: 13 classes, no reasons for kept, no 'kept' for rejected
    legend = layers["Ortho markings raster"].renderer().legendSymbologyItems()
    assert [label for label, _ in legend] == [c.label for c in CLASSES]
    assert [c.value() for c in layers["Kept matches"].renderer().categories()] == ["kept"]
    rejected = [c.value() for c in layers["Rejected matches"].renderer().categories()]
    assert rejected and "kept" not in rejected
    assert set(rejected) == {f["reason"] for f in layers["Rejected matches"].getFeatures()}
    assert all(stages.current(k, folder) for k in stages.STAGES)
    _check_chain(folder, test_scene, cp_layer)

    assert dock.apply_transform()
    ok, message = wait(dock.runner, 300)
    assert ok, message
    registered = os.path.join(folder, "registered", "pointcloud_registered.laz")
    assert os.path.exists(registered)
    assert registered in qgis_iface.messageBar().get_messages(Qgis.MessageLevel.Success)[-1]


def test_a_failing_stage_reports_the_engine_message(dock, wait, tmp_path, qgis_iface):
    broken = tmp_path / "broken.laz"
    broken.write_bytes(b"LASF" + b"\0" * 100)
    dock.pc_files.setFilePath(str(broken))
    assert dock.run_stage("rasterize")
    ok, message = wait(dock.runner)
    assert not ok and message.startswith("Rasterize point cloud failed: point cloud")
    assert "broken.laz" in message and "broken.laz" in dock.status.text()
    assert "broken.laz" in qgis_iface.messageBar().get_messages(Qgis.MessageLevel.Critical)[-1]
    assert not os.path.exists(stages.files(str(tmp_path / "run"))["intensity"])
    assert not os.path.exists(tmp_path / "run")   # the failed run left no empty folder
    assert dock.run_all_button.isEnabled()  # ready for the next try
    dock.output_folder.setFilePath(str(tmp_path / "other"))
    assert dock.status.text() == "Ready."  # no stale line about another folder


def test_shutdown_mid_run_waits_for_the_task(dock, tmp_path):
    from qgis.core import QgsApplication

    ended = []
    dock.runner.finished.connect(lambda ok, message: ended.append(ok))
    assert dock.run_stage("rasterize")
    dock.runner.shutdown()  # what plugin unload does
    assert not dock.runner.is_running()
    for _ in range(20):  # the task's late signals reach a runner that has let go
        QgsApplication.processEvents()
    assert ended in ([], [False])  # at most one 'cancelled', never a success
    assert QgsApplication.taskManager().countActiveTasks() == 0
    folder = tmp_path / "run"
    assert not folder.exists() or [n for n in os.listdir(folder) if ".part" in n] == []


@pytest.mark.slow
def test_whole_drive_from_the_dock(dock, wait, tmp_path, qgis_iface):
    """The corridor mode: a drive in three LAZ tiles over a VRT ortho, its middle segment
    without paint, registered in the background; the summary says which segments were
    bridged, the shift field arrives styled in the run's group, the report is the corridor's."""
    from qgis.core import QgsProject, QgsRasterLayer

    from semantic_registration.core.synthetic.corridor import CorridorParams, generate_corridor
    from semantic_registration.tests.cli.test_corridor import SCENE
    from semantic_registration.ui.summary import summary_rows

    _require("corridor")
    drive = generate_corridor(str(tmp_path / "drive"), CorridorParams(**SCENE))
    ortho = QgsRasterLayer(drive["vrt"], "drive ortho")
    QgsProject.instance().addMapLayer(ortho)
    dock.ortho_combo.setLayer(ortho)
    dock.pc_files.setFilePath(" ".join(f'"{p}"' for p in drive["laz"]))
    dock.max_offset.setValue(2.0)
    dock.max_rotation.setValue(2.0)
    folder = str(tmp_path / "run")
    assert dock.parameters()["pointclouds"] == drive["laz"]
    assert dock.run_corridor(), dock.status.text()
    ok, message = wait(dock.runner, 900)
    assert ok, message
    rows = dict((label, value) for label, value, *_ in summary_rows(dock.summary()))
    assert rows["Corridor"] == "2 of 3 segments trusted"
    assert rows["Bridged"].startswith("segments 1 ")
    shift = group_layers(run_group(folder))["Corridor shift field (band 1 dx, band 2 dy, m)"]
    assert shift.isValid() and shift.bandCount() == 2
    assert shift.renderer().type() == "singlebandgray"
    assert dock.report_path() == os.path.join(folder, "corridor_report.html")
    assert dock.report_button.isEnabled()
    assert "2 of 3 corridor segments trusted" in \
        qgis_iface.messageBar().get_messages(Qgis.MessageLevel.Success)[-1]
