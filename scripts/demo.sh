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

echo "demo: rasterizing the point cloud's ground intensity on the ortho grid ..."
run semreg:rasterizepointcloud -- POINTCLOUDS="$out/scene/pointcloud.laz" \
  REFERENCE="$out/scene/ortho.tif" OUTPUT="$out/intensity.tif"

.venv/bin/python scripts/demo_figure.py "$out/scene/ortho.tif" "$out/intensity.tif" \
  "$out/demo_side_by_side.png"

cat <<MSG
demo: done. Outputs in $out:
  scene/ortho.tif               UAV orthophoto (reference)
  scene/pointcloud.laz          MLS point cloud, misaligned by the truth transform
  scene/truth_transform.json    what registration must recover
  scene/markings_truth.gpkg     marking polygons with their class
  scene/control_points.gpkg     control points (also scene/control_points.points)
  intensity.tif                 ground intensity raster on the ortho grid (+ point counts)
  demo_side_by_side.png         ortho and intensity side by side
MSG
