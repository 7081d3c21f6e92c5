#!/usr/bin/env bash
# The main job on the bundled demo data, headless through qgis_process:
# generate the demo scene, run the pipeline stages, print where the outputs are.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${DEMO_OUTPUT:-$(pwd)/demo_output}"
run() { scripts/semreg-process --json run "$@" > "$out/last_run.json"; }
mkdir -p "$out"

echo "demo: generating the synthetic demo scene (seed 7, 80 m of road, 2 cm ortho) ..."
run semreg:syntheticscene -- SEED=7 LENGTH=80 OUTPUT_FOLDER="$out/scene"

echo "demo: registering the point cloud to the ortho (semreg:register) ..."
run semreg:register -- ORTHO="$out/scene/ortho.tif" POINTCLOUDS="$out/scene/pointcloud.laz" \
  CONTROL_POINTS="$out/scene/control_points.gpkg" WRITE_REGISTERED=true \
  OUTPUT_FOLDER="$out/run"

.venv/bin/python scripts/demo_figure.py "$out/scene/ortho.tif" "$out/run/intensity.tif" \
  "$out/demo_side_by_side.png"
.venv/bin/python scripts/demo_summary.py "$out/scene" "$out/run"

cat <<MSG
demo: done. Outputs in $out:
  scene/ortho.tif               UAV orthophoto (reference)
  scene/pointcloud.laz          MLS point cloud, misaligned by the truth transform
  scene/truth_transform.json    what registration must recover
  scene/markings_truth.gpkg     marking polygons with their class
  scene/control_points.gpkg     control points (also scene/control_points.points)
  run/                          every product of semreg:register: intensity.tif, semantic
                                rasters and markings, matches (kept/rejected), transform.json,
                                matches_kept.points, report.html, run_manifest.json,
                                registered/pointcloud_registered.laz
  demo_side_by_side.png         ortho and intensity side by side
MSG
