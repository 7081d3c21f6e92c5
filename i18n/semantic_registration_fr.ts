<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="fr">
  <context>
    <name>ApplyTransformAlgorithm</name>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="19" />
      <source>Apply transform</source>
      <translation>Appliquer la transformation</translation>
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="20" />
      <source>Stage 7. Writes registered copies of LAS/LAZ point clouds (streamed; every point attribute and VLR kept, header bounds and offsets updated), rasters (the affine goes into the geotransform: no resampling) and vector files. Inputs are never overwritten. Also writes the transform as a PDAL filters.transformation pipeline (pdal_transformation.json) for PDAL users. Given a corridor correction (from semreg:registercorridor), LAS/LAZ files are corrected point by point at each point's GPS time instead, with no step at segment joins.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="30" />
      <source>LAS/LAZ files, rasters (GeoTIFF…) and vector files (GeoPackage…) in the point cloud's coordinates. A LAS/LAZ file in another CRS than the transform's is moved into that CRS with PROJ first, and its copy is written in it.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="30" />
      <source>Files to register</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="35" />
      <source>Transform from semreg:estimatetransform (point cloud → reference), or a corridor correction (corridor.json) from semreg:registercorridor.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="35" />
      <source>Transform JSON</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="38" />
      <source>Added to each input's file name for its registered copy.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="38" />
      <source>Name suffix</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="40" />
      <source>Folder for the registered copies and the PDAL pipeline.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="40" />
      <source>Output folder</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="43" />
      <source>Registered files</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_apply_transform.py" line="44" />
      <source>PDAL 4×4 matrix</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>AssessAccuracyAlgorithm</name>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="24" />
      <source>Assess accuracy</source>
      <translation>Évaluer la précision</translation>
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="25" />
      <source>Stage 6. Applies a transform to the point-cloud end of each enabled control point and compares it with the reference end: per-point residuals (dx, dy, 2D), RMSE in x, y and 2D, mean error and the share under 5 and 10 cm, for control and check points apart. Without a transform file the transform is fitted on the control points, and leave-one-out residuals are added. MAX_RMSE turns it into a quality gate: the algorithm fails (qgis_process exits non-zero) when the check-point RMSE (control, if there are no check points) exceeds it.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="35" />
      <source>Control-point layer (fields gcp_id, src_x, src_y, dst_x, dst_y, enabled, role, origin).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="35" />
      <source>Control points</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="39" />
      <source>Transform from semreg:estimatetransform. Leave empty to fit one on the control points (role 'control') and assess it on the check points.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="39" />
      <source>Transform JSON</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="43" />
      <source>Model fitted on the control points when no transform file is given (auto: see semreg:estimatetransform; with few points it compares them by leave-one-out).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="43" />
      <source>Model when fitting</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="47" />
      <source>Quality gate for batch runs: fail when the check-point 2D RMSE exceeds this.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="47" />
      <source>Fail above RMSE (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="51" />
      <source>Residual vectors</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_assess_accuracy.py" line="55" />
      <source>Per-point residual vectors at the reference positions, with dx, dy, d2.</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>EstimateTransformAlgorithm</name>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="21" />
      <source>Estimate transform</source>
      <translation>Estimer la transformation</translation>
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="22" />
      <source>Stage 5. Fits the transform that maps point-cloud coordinates onto the ortho (X = a·x + b·y + e, Y = c·x + d·y + f) by least squares on the matches, around a local origin so large map coordinates lose no precision. Writes the transform JSON (with residual statistics, standard errors, the decomposition into scales, rotation and shear, and warnings), the residual vectors and a QGIS Georeferencer .points file of the matches used. With the two semantic rasters, the transform is verified against all the markings of the overlap; a failed verification (or a doubtful one, unless accepted; without the rasters it cannot be verified and is doubtful) writes no transform and says why. With the rasters, when the matches are fewer than 6 or their transform is not accepted, the alignment of the whole overlap is refined on the windows and verified in its place (it must then set itself apart from the search's other hypotheses); the better verdict stands, and the residuals and .points file then list the windows.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="38" />
      <source>Matches, normally the kept ones from semreg:filtermatches.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="38" />
      <source>Matches</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="41" />
      <source>Skip features whose status is 'rejected' (for a layer that holds both).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="41" />
      <source>Use only kept matches</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="43" />
      <source>auto (default): the affine only where the matches cover an area (spread ratio 0.4 or more) and predict each half of themselves from the other half at least 5 % better with it, else the similarity. Matches along a single road lie in a thin strip: an affine fitted on them tilts its cross-road terms with the markings' small segmentation biases and errs more the farther from the road it is used. Or affine (6 parameters, the paper's), similarity (4: shift, rotation, one scale) or translation (2).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="43" />
      <source>Transform model</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="62" />
      <source>The point cloud's intensity raster: with it, the refinement compares only the cells the point cloud covers (a marking the drive half saw would pull a window).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="62" />
      <source>Target raster (intensity)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="66" />
      <source>The prior of the verification's search over the whole overlap: the point cloud's largest shift at the centre of its data.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="66" />
      <source>Largest expected offset (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="71" />
      <source>... and its largest rotation about that centre.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="71" />
      <source>Largest rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="75" />
      <source>Write a transform the verification doubts (or could not verify, without the semantic rasters), after checking it yourself. A failed one is never written.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="75" />
      <source>Accept a doubtful transform</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="79" />
      <source>The transform file read by semreg:assessaccuracy and semreg:applytransform.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="79" />
      <source>Transform JSON</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="82" />
      <source>Residual vectors</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="86" />
      <source>Lines from each match's reference point to where the transform puts its point-cloud point (fields dx, dy, residual).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="88" />
      <source>The matches used, as a QGIS Georeferencer .points file.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="88" />
      <source>Georeferencer .points file</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="94" />
      <source>Warnings</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_estimate_transform.py" line="95" />
      <source>Verification verdict</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>ExportTrainingTilesAlgorithm</name>
    <message>
      <location filename="../processing/alg_export_training.py" line="19" />
      <source>Export training tiles (YOLO-seg)</source>
      <translation>Exporter des tuiles d'entraînement (YOLO-seg)</translation>
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="21" />
      <source>Cuts a raster (ortho or intensity) into square 8-bit RGB image tiles and writes, for each, a YOLO segmentation label file (class index and the marking polygons in normalised tile coordinates) from a layer of hand-digitised markings, plus a dataset.yaml whose names follow the plugin's class table. Train a YOLOv8/YOLO11-seg model on it, export it to ONNX and use it in semreg:segmentmarkings.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="29" />
      <source>The raster to cut. Intensity rasters are stretched to 8 bits (2–98 %) the same way semreg:segmentmarkings feeds a model.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="29" />
      <source>Raster (ortho or intensity)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="32" />
      <source>Polygons of road markings in the raster's CRS.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="32" />
      <source>Digitised markings</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="35" />
      <source>Field holding each marking's class: a class name of the plugin (e.g. stop_line) or its id (1–13).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="35" />
      <source>Class field</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="39" />
      <source>Edge of the square tiles, the model's input size (640 for YOLO).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="39" />
      <source>Tile size (px)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="42" />
      <source>Pixels shared by neighbouring tiles.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="42" />
      <source>Overlap (px)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="45" />
      <source>Share of the tiles set aside for validation, drawn at random.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="45" />
      <source>Validation share</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="48" />
      <source>Random seed of the train/validation draw.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="48" />
      <source>Seed</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="50" />
      <source>png (lossless) or jpg (smaller).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="50" />
      <source>Image format</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="53" />
      <source>New (or empty) folder for images/, labels/ and dataset.yaml.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="53" />
      <source>Output folder</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_export_training.py" line="55" />
      <source>dataset.yaml</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>FilterMatchesAlgorithm</name>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="21" />
      <source>Filter matches</source>
      <translation>Filtrer les appariements</translation>
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="22" />
      <source>Stage 4. Rejects wrong matches, each with its reason: 'semantic' when the two ends carry different marking classes, 'poor_class' for classes that make poor anchors (long lines) when asked, 'prior' when the ends are farther apart than the point cloud's error can be, and 'ransac' when off the consensus transform. Writes the kept and the rejected matches as two layers.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="30" />
      <source>Match lines from semreg:matchfeatures (fields src_x, src_y, dst_x, dst_y, score, src_class, dst_class, method).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="30" />
      <source>Matches</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="34" />
      <source>Drop a match whose two ends carry different classes (the paper's constraint).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="34" />
      <source>Semantic constraint</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="36" />
      <source>Also drop matches on long lines (edge, directional restriction and no-parking lines), whose points slide along the line.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="36" />
      <source>Drop poor-anchor classes</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="39" />
      <source>The point cloud's largest shift at the centre of the matches: a match longer than this and the rotation below allow cannot be right, whatever its score. 0 turns the test off.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="39" />
      <source>Largest expected offset (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="45" />
      <source>The point cloud's largest rotation about that centre: a match at distance r from it may be longer than the offset by what this rotation moves a point at r.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="45" />
      <source>Largest rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="50" />
      <source>Largest distance to the consensus transform for a match to be kept, in map units. About five cells: 0.1 m at 2 cm, 1 m at 0.2 m.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="50" />
      <source>RANSAC threshold (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="55" />
      <source>Model RANSAC fits: auto (default) and affine fit the affine (6 parameters), the most tolerant, so no true match is lost before semreg:estimatetransform chooses the model; similarity (4) or translation (2).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="55" />
      <source>Transform model</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="65" />
      <source>Kept</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="66" />
      <source>Rejected</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_filter_matches.py" line="70" />
      <source>Counts (JSON)</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>InstallerDialog</name>
    <message>
      <location filename="../ui/installer_dialog.py" line="36" />
      <source>Semantic Registration — Python packages</source>
      <translation>Recalage sémantique — paquets Python</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="39" />
      <source>The plugin needs these Python packages in the Python QGIS runs. Missing ones are installed with pip into a folder of your QGIS profile, used by this plugin only:</source>
      <translation>L'extension a besoin de ces paquets Python dans le Python de QGIS. Ceux qui manquent sont installés avec pip dans un dossier de votre profil QGIS, réservé à cette extension :</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="46" />
      <source>pip runs with {python}</source>
      <translation>pip s'exécute avec {python}</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="56" />
      <source>Offline: install from this folder of wheels instead of PyPI (see the README).</source>
      <translation>Hors ligne : installer depuis ce dossier de wheels au lieu de PyPI (voir le README).</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="58" />
      <source>Wheel folder (offline)</source>
      <translation>Dossier de wheels (hors ligne)</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="72" />
      <source>Install</source>
      <translation>Installer</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="73" />
      <source>Cancel</source>
      <translation>Annuler</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="74" />
      <source>Close</source>
      <translation>Fermer</translation>
    </message>
    <message>
      <location filename="../ui/installer_dialog.py" line="97" />
      <source>Installing …</source>
      <translation>Installation …</translation>
    </message>
  </context>
  <context>
    <name>MatchFeaturesAlgorithm</name>
    <message>
      <location filename="../processing/alg_match_features.py" line="20" />
      <source>Match features</source>
      <translation>Apparier les points caractéristiques</translation>
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="21" />
      <source>Stage 3. Finds tie points between the point cloud's intensity raster (target) and the orthophoto (reference). Both are resampled to one cell size over their overlap, so a difference in resolution does not matter, and matched window by window: each window pair is the same map window in both rasters. By default the semantic rasters of semreg:segmentmarkings are matched, drawn alike for both sensors (each class one grey level on black), with XFeat + LighterGlue; windows without markings are skipped. First the target's rotation (up to ±30° by default, beyond the paper's 15° limit) and offset are found by correlating all the markings of both semantic rasters over the whole overlap, so a repeated pattern cannot outvote the rest; every window is then matched with the target pre-aligned, and per window only the matches that agree on one residual near the alignment are kept (this removes matches off by one stripe of a crossing). Output: match lines from target to reference point with the class at each end (for semreg:filtermatches).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="38" />
      <source>The UAV orthophoto (RGB) the point cloud is registered to.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="38" />
      <source>Reference raster (ortho)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="40" />
      <source>The point cloud's ground-intensity raster from semreg:rasterizepointcloud, in the ortho's CRS.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="40" />
      <source>Target raster (intensity)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="43" />
      <source>Class raster of the ortho from semreg:segmentmarkings (0 = background). Needed to match on semantic images; otherwise it gives each match its class.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="44" />
      <source>Reference semantic raster</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="47" />
      <source>Class raster of the intensity raster from semreg:segmentmarkings.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="48" />
      <source>Target semantic raster</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="50" />
      <source>xfeat_lighterglue: fast learned detector + matcher (default); aliked_lightglue: slower, more accurate; sift_flann, rootsift_flann: the paper's hand-crafted baselines; custom_onnx: your own detector and matcher files (below).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="50" />
      <source>Method</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="54" />
      <source>semantic: the class images (robust across sensors); original: the ortho's luminance against the stretched intensity, for comparison.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="54" />
      <source>Match on</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="58" />
      <source>Both rasters are resampled to this cell for matching. Default: the coarser of the two rasters' cells.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="58" />
      <source>Common cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="62" />
      <source>Edge of the square windows matched at a time (1024 cells: 20 m at 2 cm).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="62" />
      <source>Window size (cells)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="65" />
      <source>Least overlap of neighbouring windows, so markings on a window edge are matched whole in one of them. Less than half the window.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="65" />
      <source>Window overlap (cells)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="69" />
      <source>The point cloud's largest shift at the centre of its data: the alignment is searched within it, and a match farther than this from where the alignment puts it is dropped, however good its score.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="69" />
      <source>Largest expected offset (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="74" />
      <source>The alignment is searched over target rotations up to ± this angle about the centre of its data (beyond the learned matchers' 15° limit). 0: no rotation.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="74" />
      <source>Largest rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="78" />
      <source>Per window, keep the matches within this distance of the residual most matches agree on after the alignment. Default: 4 cells. 0 turns it off.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="78" />
      <source>Consistency tolerance (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="83" />
      <source>Matches scoring below this (matcher confidence, or SIFT's ratio-test margin) are dropped.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="83" />
      <source>Least match score</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="87" />
      <source>The strongest keypoints kept per window image; fewer is faster (the learned matchers' time grows with the square). 0: the method's default (1536 learned, 4096 SIFT).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="87" />
      <source>Keypoints per image</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="92" />
      <source>A window is skipped when a semantic raster marks less than this share of its cells on either side.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="92" />
      <source>Least marking share</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="96" />
      <source>custom_onnx: keypoint detector with input 'image' [1,C,H,W] (float, 0..1) and outputs 'keypoints' [1,N,2] (pixels), 'scores' [1,N], 'descriptors' [1,N,D].</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="96" />
      <source>Custom detector (ONNX)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="100" />
      <source>custom_onnx: matcher with inputs 'kpts0', 'kpts1' (normalised as LightGlue does), 'desc0', 'desc1' and outputs 'matches0' [K,2] + 'mscores0' [K], or the SuperGlue form 'matches0' [1,M] + 'matching_scores0' [1,M].</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="100" />
      <source>Custom matcher (ONNX)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="106" />
      <source>Matches</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="108" />
      <source>GeoPackage of match lines (target point → reference point) with src_x, src_y, dst_x, dst_y, score, src_class, dst_class and method.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_match_features.py" line="114" />
      <source>Summary (JSON)</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>OptionLabels</name>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Cloth simulation filter</source>
      <translation>Filtre par simulation de tissu</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Class 2 of the files</source>
      <translation>Classe 2 des fichiers</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Every point</source>
      <translation>Tous les points</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>XFeat + LighterGlue (fast)</source>
      <translation>XFeat + LighterGlue (rapide)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>ALIKED + LightGlue (accurate)</source>
      <translation>ALIKED + LightGlue (précis)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>SIFT + FLANN (classical)</source>
      <translation>SIFT + FLANN (classique)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>RootSIFT + FLANN (classical)</source>
      <translation>RootSIFT + FLANN (classique)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Your ONNX detector and matcher</source>
      <translation>Votre détecteur et apparieur ONNX</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Automatic: affine where the matches show it, else similarity</source>
      <translation>Automatique : affine si les appariements la montrent, sinon similitude</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Affine (6 parameters)</source>
      <translation>Affine (6 paramètres)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Similarity (4 parameters)</source>
      <translation>Similitude (4 paramètres)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Translation (2 parameters)</source>
      <translation>Translation (2 paramètres)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Classical (no training needed)</source>
      <translation>Classique (sans apprentissage)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>YOLO-seg ONNX models</source>
      <translation>Modèles ONNX YOLO-seg</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Shipped markings network (U-Net)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Marking rasters</source>
      <translation>Rasters du marquage</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Original rasters</source>
      <translation>Rasters d'origine</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Orthophoto (RGB)</source>
      <translation>Orthophoto (RVB)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Point-cloud intensity</source>
      <translation>Intensité du nuage de points</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Mean</source>
      <translation>Moyenne</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Maximum</source>
      <translation>Maximum</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Median</source>
      <translation>Médiane</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Keep as measured (float)</source>
      <translation>Telle que mesurée (réel)</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Stretch to 8 bits</source>
      <translation>Étirer sur 8 bits</translation>
    </message>
    <message>
      <location filename="../processing/labels.py" line="7" />
      <source>Stretch to 16 bits</source>
      <translation>Étirer sur 16 bits</translation>
    </message>
  </context>
  <context>
    <name>RasterizePointCloudAlgorithm</name>
    <message>
      <location filename="../processing/alg_rasterize.py" line="25" />
      <source>Rasterize point cloud intensity</source>
      <translation>Rastériser l'intensité du nuage de points</translation>
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="26" />
      <source>Stage 1. Turns one or many LAS/LAZ files (a drive split into tiles) into a ground intensity GeoTIFF: ground points are selected (cloth simulation filter, the file's class 2, or all points), their intensity is gridded (mean, max or median per cell), narrow holes are filled by linear (TIN) interpolation, and a maximum filter makes markings crisp. Band 2 holds the ground points per cell. Given a reference raster (the ortho), the grid takes its cell size and is snapped to its pixels over the overlap (the points moved into its CRS when theirs differs). Points stream in chunks and the raster is written by tile, so long drives fit in bounded memory.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="39" />
      <source>One or more LAS/LAZ files of the drive; any LAS version and point format.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="39" />
      <source>Point clouds (LAS/LAZ)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="42" />
      <source>The output grid snaps to this raster's pixels and takes its cell size (unless a cell size is given). Must overlap the point clouds. In another CRS than theirs (a national grid against the drone's UTM), the points are moved into its CRS with PROJ as they are read, and the output is in its CRS, as semreg:register does.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="42" />
      <source>Reference raster (ortho)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="49" />
      <source>Output cell size in map units. Default: the reference raster's pixel size.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="49" />
      <source>Cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="52" />
      <source>Output extent when no reference is given. Default: the point clouds' bounds.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="52" />
      <source>Extent</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="54" />
      <source>CRS of the point clouds when their files carry none (or carry a wrong one).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="54" />
      <source>Override CRS</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="56" />
      <source>csf: cloth simulation filter (the paper's; works on unclassified drives); classification: the files' ASPRS class 2; none: every point.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="56" />
      <source>Ground selection</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="60" />
      <source>Distance between the cloth's nodes.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="60" />
      <source>CSF cloth resolution (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="63" />
      <source>1 for steep terrain … 3 for flat roads.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="63" />
      <source>CSF rigidness</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="66" />
      <source>Points this close to the cloth count as ground (kerbs are about 0.15 m).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="66" />
      <source>CSF ground threshold (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="70" />
      <source>Intensity of a cell from its ground points: mean, max or median.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="70" />
      <source>Cell value</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="73" />
      <source>Holes up to this width are filled by TIN interpolation; wider ones stay nodata.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="73" />
      <source>Largest gap filled (cells)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="76" />
      <source>none keeps intensity as float; uint8/uint16 stretch 2–98 % to that type.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="76" />
      <source>Normalise</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="79" />
      <source>Size of the maximum filter that makes markings crisp (odd; 0 or 1 for none).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="79" />
      <source>Maximum filter (px)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="82" />
      <source>GeoTIFF: band 1 intensity, band 2 ground points per cell.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_rasterize.py" line="82" />
      <source>Intensity raster</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>RegisterAlgorithm</name>
    <message>
      <location filename="../processing/alg_register.py" line="47" />
      <source>Register point cloud to ortho (full run)</source>
      <translation>Recaler le nuage de points sur l'ortho (chaîne complète)</translation>
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="48" />
      <source>Runs the whole chain: rasterize the point clouds' ground intensity on the ortho grid, segment road markings in both rasters, match keypoints on the semantic images, drop matches whose classes differ, RANSAC, fit the transform, verify it against all the markings of the overlap and assess it. A transform the verification fails (or doubts, unless accepted) ends the run with the reasons and no transform.json. Every product goes into the output folder (intensity raster, semantic rasters, marking polygons, kept and rejected matches, transform JSON, verification, .points, report, and the registered LAZ when asked), with a run manifest of inputs, parameters, versions, model hashes and timings per stage.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="62" />
      <source>The UAV orthophoto the point cloud is registered to (a GeoTIFF or a VRT of a mosaic): only the window the point cloud can lie on under the offset and rotation limits is read.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="62" />
      <source>Orthophoto (reference)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="66" />
      <source>One or more LAS/LAZ files of the drive, all in one CRS: the ortho's, or another one whose points are moved into the ortho's CRS with PROJ as they are read (the transform and the registered copies are then in the ortho's CRS).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="66" />
      <source>Point clouds (LAS/LAZ)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="71" />
      <source>The point clouds' CRS, for files that do not carry one (or carry a wrong one).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="71" />
      <source>Point-cloud CRS (override)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="74" />
      <source>Cell size of the intensity raster and of matching. Default: the ortho's pixel size.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="74" />
      <source>Cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="77" />
      <source>Folder for every product of the run (created if missing).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="77" />
      <source>Output folder</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="79" />
      <source>csf: cloth simulation filter; classification: class 2 of the files; none.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="79" />
      <source>Ground selection</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="82" />
      <source>classical: training-free marking extraction; onnx: your YOLO-seg models below; learned: the plugin's shipped markings network (models/markings_unet.onnx), or networks of its kind given below.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="82" />
      <source>Segmentation</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="89" />
      <source>Ultralytics YOLOv8/YOLO11-seg ONNX export, used when segmentation is 'onnx' (with 'learned': another markings network in place of the shipped one).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="93" />
      <source>Maps the models' labels onto the plugin's classes.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="93" />
      <source>Class map (JSON)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="96" />
      <source>Keypoint detector and matcher: XFeat + LighterGlue (fast default), ALIKED + LightGlue (accurate), SIFT/RootSIFT + FLANN (classical baselines).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="96" />
      <source>Matching method</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="100" />
      <source>semantic: the marking rasters (the paper's way); original: the rasters themselves.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="100" />
      <source>Match on</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="102" />
      <source>Upper bound of the point cloud's shift at the centre of its data. A rotation about that centre (below) moves far points farther: the two are combined over the area, so give each as you know it.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="102" />
      <source>Largest expected offset (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="107" />
      <source>Rotations up to this (about the centre of the point cloud's data) are searched over the whole overlap before matching.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="107" />
      <source>Largest rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="112" />
      <source>Drop matches on long lines (edge, restriction, no-parking lines).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="112" />
      <source>Drop poor-anchor classes</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="115" />
      <source>auto (default; see semreg:estimatetransform): the affine when the matches determine its shear and second scale, else the similarity. Or affine (6 parameters), similarity (4) or translation (2).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="115" />
      <source>Transform model</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="120" />
      <source>Largest residual of a kept match. Default: five cells.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="120" />
      <source>RANSAC threshold (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="123" />
      <source>Keep a transform the verification doubts (e.g. markings that repeat, or matches on a single marking), after checking it yourself. A failed one is never kept.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="123" />
      <source>Accept a doubtful transform</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="127" />
      <source>Control/check points to assess the result on (else the kept matches are used).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="127" />
      <source>Control points</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="131" />
      <source>Also write registered copies of the point clouds into &lt;folder&gt;/registered.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="131" />
      <source>Write registered LAZ</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register.py" line="139" />
      <source>Verification verdict</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>RegisterCorridorAlgorithm</name>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="28" />
      <source>Register a whole drive (corridor)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="29" />
      <source>Registers a drive whose error drifts along it: the drive is cut into segments by GPS time (or along its main axis when the points carry no time), each segment is registered against the ortho window it touches with the full chain and its verification; then one correction is fitted to the paint windows of all trusted segments together: a heading error and a shift of the drive at a knot per segment and one at each join, linear in GPS time between knots. A segment its verification refused (repeated markings) between trusted neighbours is registered once more, within 0.3 m of where they place it. Segments that were refused or disagree with their neighbours have no say in it: they are bridged from the trusted ones and flagged; where such a segment shows lines near trusted ones and they agree, its lines still fix the correction across the road, never along it. Segments run as Dask tasks (a local cluster, or an existing one); a rerun into the same folder skips finished segments. Writes corridor.json, corridor_shift.tif (the correction per place: bands dx and dy in metres, in the ortho's CRS, nodata away from the drive), segments.json, corridor_manifest.json, corridor_report.html (the drift plot) and one folder per segment.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="50" />
      <source>The UAV ortho: a GeoTIFF or a VRT over its tiles (only the tiles under a segment are read).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="50" />
      <source>Orthophoto (reference)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="53" />
      <source>Every LAS/LAZ tile of the drive, all in one CRS: the ortho's, or another one (a national grid), whose points are then moved into the ortho's CRS with PROJ as they are read; the correction is in the ortho's CRS.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="53" />
      <source>Drive tiles (LAS/LAZ)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="58" />
      <source>The tiles' CRS, for files that do not carry one (or carry a wrong one).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="58" />
      <source>Point-cloud CRS (override)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="61" />
      <source>Folder for the corridor products; a rerun into it skips finished segments.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="61" />
      <source>Output folder</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="63" />
      <source>Metres of path per segment: short enough that the error is nearly linear within one, long enough to hold several markings.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="63" />
      <source>Segment length (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="67" />
      <source>Cell size of the intensity rasters and of matching. Default: the ortho's pixel size.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="67" />
      <source>Cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="71" />
      <source>Upper bound of the drive's position error anywhere along it.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="71" />
      <source>Largest expected offset (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="74" />
      <source>Upper bound of a segment's rotation (the heading error) searched before matching.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="74" />
      <source>Largest rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="78" />
      <source>Use segments whose verification is doubtful as they are (else they are bridged from their neighbours and flagged).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="78" />
      <source>Trust doubtful segments</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="82" />
      <source>A segment moving its centre farther than this from what its trusted neighbours say is bridged and flagged.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="82" />
      <source>Largest disagreement with neighbours (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="87" />
      <source>auto: Dask when it is installed, else one segment after the other; dask; sequential.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="87" />
      <source>Engine</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="91" />
      <source>Worker processes of the local cluster (one thread each); 0: the machine's cores.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="91" />
      <source>Dask workers</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="94" />
      <source>Address of an existing Dask scheduler (e.g. tcp://10.0.0.5:8786) to run the segments on instead of a local cluster; its workers must reach the files.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="94" />
      <source>Dask scheduler address</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="98" />
      <source>Also write corrected copies of the tiles into ‹folder›/registered.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="98" />
      <source>Write corrected LAZ</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="101" />
      <source>Cell size of corridor_shift.tif, the correction per place (the correction changes over tens of metres, so a metre is plenty).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="101" />
      <source>Shift field cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="105" />
      <source>How far either side of the drive's path the shift field has values; farther cells are nodata.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="105" />
      <source>Shift field reach (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="115" />
      <source>Correction as a shift field</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="119" />
      <source>Flagged segments</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_register_corridor.py" line="121" />
      <source>Corrected tiles</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>RegistrationDock</name>
    <message>
      <location filename="../ui/dock.py" line="108" />
      <source>Python packages</source>
      <translation>Paquets Python</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="114" />
      <source>Install packages…</source>
      <translation>Installer les paquets…</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="128" />
      <source>Inputs</source>
      <translation>Entrées</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="133" />
      <source>The UAV orthophoto (reference).</source>
      <translation>L'orthophoto de drone (référence).</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="134" />
      <source>Orthophoto</source>
      <translation>Orthophoto</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="138" />
      <source>Point-cloud files of the drive</source>
      <translation>Fichiers du nuage de points du parcours</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="140" />
      <source>Point cloud files</source>
      <translation>Fichiers du nuage de points</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="144" />
      <source>Used when no file is chosen above: the layer's LAS/LAZ file.</source>
      <translation>Utilisée si aucun fichier n'est choisi ci-dessus : le fichier LAS/LAZ de la couche.</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="145" />
      <source>… or layer</source>
      <translation>… ou couche</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="151" />
      <source>Control points</source>
      <translation>Points d'appui</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="155" />
      <source>Method</source>
      <translation>Méthode</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="161" />
      <source>Preset</source>
      <translation>Préréglage</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="167" />
      <source>ortho's pixel size</source>
      <translation>pixel de l'ortho</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="169" />
      <source>Cell size</source>
      <translation>Taille de cellule</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="172" />
      <source>Folder for the run's products</source>
      <translation>Dossier des produits du calcul</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="174" />
      <source>Output folder</source>
      <translation>Dossier de sortie</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="179" />
      <source>Advanced</source>
      <translation>Avancé</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="187" />
      <source>Largest offset</source>
      <translation>Décalage maximal</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="193" />
      <source>Largest rotation</source>
      <translation>Rotation maximale</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="197" />
      <source>Transform model</source>
      <translation>Modèle de transformation</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="201" />
      <source>Ground selection</source>
      <translation>Sélection du sol</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="206" />
      <source>Markings found by</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/dock.py" line="207" />
      <source>Drop matches on long lines (poor anchors)</source>
      <translation>Écarter les appariements sur les lignes longues (mauvais ancrages)</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="209" />
      <source>Accept a transform the verification doubts</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/dock.py" line="210" />
      <source>Off: a doubtful verdict (markings that repeat, matches on one marking, a prior too tight) stops the run with its reasons. Turn on only after checking the result yourself. A failed verdict is never accepted.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/dock.py" line="215" />
      <source>Full run also writes the registered LAZ</source>
      <translation>La chaîne complète écrit aussi le LAZ recalé</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="220" />
      <source>Run</source>
      <translation>Exécution</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="229" />
      <source>Run all stages</source>
      <translation>Exécuter toutes les étapes</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="230" />
      <source>semreg:register: every stage in one background run.</source>
      <translation>semreg:register : toutes les étapes en un calcul d'arrière-plan.</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="233" />
      <source>Register the whole drive (corridor)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/dock.py" line="234" />
      <source>semreg:registercorridor: the drive cut into segments along its path, each registered and verified, then one correction that varies smoothly along the path; segments that fail are bridged from their neighbours and flagged.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/dock.py" line="245" />
      <source>Cancel</source>
      <translation>Annuler</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="250" />
      <source>Ready.</source>
      <translation>Prêt.</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="256" />
      <source>Result</source>
      <translation>Résultat</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="262" />
      <source>Apply to point cloud</source>
      <translation>Appliquer au nuage de points</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="267" />
      <source>Open report</source>
      <translation>Ouvrir le rapport</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="359" />
      <source>Cancelling …</source>
      <translation>Annulation …</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="376" />
      <source>{step} …</source>
      <translation>{step} …</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="389" />
      <source>{step}: {stage}</source>
      <translation>{step} : {stage}</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="404" />
      <source>Done.</source>
      <translation>Terminé.</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="410" />
      <source>Cancelled; no partial output was kept.</source>
      <translation>Annulé ; aucune sortie partielle n'a été gardée.</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="435" />
      <source> — outdated: an earlier stage ran again since; run this one again</source>
      <translation> — périmé : une étape antérieure a été refaite depuis ; relancez celle-ci</translation>
    </message>
    <message>
      <location filename="../ui/dock.py" line="476" />
      <source>no web browser could be started; open the report yourself: {path}</source>
      <translation>aucun navigateur n'a pu être lancé ; ouvrez le rapport vous-même : {path}</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="34" />
      <source>Fast (XFeat + LighterGlue)</source>
      <translation>Rapide (XFeat + LighterGlue)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="35" />
      <source>Accurate (ALIKED + LightGlue)</source>
      <translation>Précis (ALIKED + LightGlue)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="36" />
      <source>Classical (SIFT + FLANN)</source>
      <translation>Classique (SIFT + FLANN)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="37" />
      <source>Rasterize</source>
      <translation>Rastériser</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="37" />
      <source>Segment</source>
      <translation>Segmenter</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="37" />
      <source>Match</source>
      <translation>Apparier</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="38" />
      <source>Filter</source>
      <translation>Filtrer</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="38" />
      <source>Estimate</source>
      <translation>Estimer</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="38" />
      <source>Assess</source>
      <translation>Évaluer</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="57" />
      <source>Intensity (point cloud)</source>
      <translation>Intensité (nuage de points)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="58" />
      <source>Ortho markings raster</source>
      <translation>Raster du marquage (ortho)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="59" />
      <source>Intensity markings raster</source>
      <translation>Raster du marquage (intensité)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="61" />
      <source>Ortho markings</source>
      <translation>Marquage (ortho)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="62" />
      <source>Intensity markings</source>
      <translation>Marquage (intensité)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="63" />
      <source>All matches</source>
      <translation>Tous les appariements</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="64" />
      <source>Kept matches</source>
      <translation>Appariements gardés</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="65" />
      <source>Rejected matches</source>
      <translation>Appariements rejetés</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="66" />
      <source>Match residuals (×100)</source>
      <translation>Résidus des appariements (×100)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="67" />
      <source>Control-point residuals (×100)</source>
      <translation>Résidus des points d'appui (×100)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="91" />
      <source>{alg} is not available in this installation</source>
      <translation>{alg} n'est pas disponible dans cette installation</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="157" />
      <source>{path} cannot be read: {err}</source>
      <translation>{path} est illisible : {err}</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="160" />
      <source>{path} is not a LAS/LAZ point cloud (a LAS or LAZ file begins with the signature LASF); choose .las or .laz files</source>
      <translation>{path} n'est pas un nuage de points LAS/LAZ (un fichier LAS ou LAZ commence par la signature LASF) ; choisissez des fichiers .las ou .laz</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="176" />
      <source>choose an output folder</source>
      <translation>choisissez un dossier de sortie</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="179" />
      <source>choose the point cloud (LAS/LAZ files or a point-cloud layer)</source>
      <translation>choisissez le nuage de points (fichiers LAS/LAZ ou couche nuage de points)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="184" />
      <source>choose the orthophoto</source>
      <translation>choisissez l'orthophoto</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="186" />
      <source>choose a control-point layer to assess on</source>
      <translation>choisissez une couche de points d'appui pour l'évaluation</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="191" />
      <source>{file} is missing in the output folder; run the stage that writes it first</source>
      <translation>{file} manque dans le dossier de sortie ; exécutez d'abord l'étape qui l'écrit</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="236" />
      <source>Rasterize point cloud</source>
      <translation>Rastérisation du nuage de points</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="248" />
      <source>Segment markings ({sensor})</source>
      <translation>Segmentation du marquage ({sensor})</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="262" />
      <source>Match features</source>
      <translation>Apparier les points caractéristiques</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="271" />
      <source>Filter matches</source>
      <translation>Filtrer les appariements</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="283" />
      <source>Estimate transform</source>
      <translation>Estimer la transformation</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="291" />
      <source>Assess accuracy</source>
      <translation>Évaluer la précision</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="309" />
      <source>Register (all stages)</source>
      <translation>Recalage (toutes les étapes)</translation>
    </message>
    <message>
      <location filename="../ui/stages.py" line="326" />
      <source>Corridor shift field (band 1 dx, band 2 dy, m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../ui/stages.py" line="334" />
      <source>Apply transform to the point cloud</source>
      <translation>Application de la transformation au nuage de points</translation>
    </message>
  </context>
  <context>
    <name>SegmentMarkingsAlgorithm</name>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="19" />
      <source>Segment road markings</source>
      <translation>Segmenter le marquage routier</translation>
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="20" />
      <source>Stage 2. Finds road markings in a UAV orthophoto or in a LiDAR ground-intensity raster (from semreg:rasterizepointcloud) and writes a semantic raster (one byte per pixel: the class id of the plugin's 13-class table, 0 = background, with a colour table) on the input's grid, and the marking polygons with class_id, class_name, score and area. 'classical' needs no model: paint is extracted as thin bright strokes against the local background (robust to shadows and intensity falloff) and each marking is classified from its shape in metres. 'learned' runs the plugin's own small network (a U-Net shipped in models/, trained on randomized synthetic roads of many marking standards; no model file needed): better than classical on crossings and edge lines, worse on arrows and dashed lanes, with more false positives (README, Stage 2). 'onnx' runs a YOLOv8/YOLO11-seg instance-segmentation model exported to ONNX on overlapping tiles and stitches markings across tile edges; a class map (JSON: model label name or id → class name) translates the model's labels.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="37" />
      <source>RGB orthophoto, or the intensity GeoTIFF of semreg:rasterizepointcloud (band 1 intensity, band 2 point count).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="37" />
      <source>Raster (ortho or intensity)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="40" />
      <source>classical: training-free paint extraction and shape rules; onnx: a YOLO-seg model (give its file below); learned: the shipped markings network (or another of its kind given as the model).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="40" />
      <source>Method</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="44" />
      <source>What the raster shows. auto: three or more bands make an ortho, one or two an intensity raster.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="44" />
      <source>Sensor</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="47" />
      <source>YOLOv8/YOLO11-seg ONNX export (input 'images' 1×3×H×W, outputs 'output0' and 'output1'); needed by the onnx method. With learned: optional, a network written by the plugin's tools/train_segmenter.py in place of the shipped one.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="47" />
      <source>ONNX model</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="52" />
      <source>JSON object from the model's label names (or ids) to the plugin's class names; labels mapped to null are dropped. Default: labels named like the plugin's classes.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="52" />
      <source>Class map (JSON)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="56" />
      <source>onnx: detections scoring below this are dropped.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="56" />
      <source>Confidence threshold</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="59" />
      <source>onnx: of two same-class detections overlapping more than this, the weaker is dropped.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="59" />
      <source>NMS IoU threshold</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="63" />
      <source>Edge of the windows the raster is processed in. 0: the model's input size (onnx), 2048 px (classical) or 1024 px (learned), plus the overlap.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="63" />
      <source>Tile size (px)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="67" />
      <source>Pixels neighbouring windows share, so markings across a window edge come out whole. -1: a quarter of the tile (onnx), or 8 m (classical) or 6 m (learned) of context.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="67" />
      <source>Tile overlap (px)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="72" />
      <source>GeoTIFF, uint8 class id per pixel (0 = background), on the input's grid.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="72" />
      <source>Semantic raster</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="75" />
      <source>Marking polygons</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="77" />
      <source>GeoPackage of the markings: class_id, class_name, score, area (m²).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="78" />
      <source>Markings</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="79" />
      <source>Sensor used</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_segment_markings.py" line="80" />
      <source>Markings per class (JSON)</source>
      <translation type="unfinished" />
    </message>
  </context>
  <context>
    <name>SemregAlgorithm</name>
    <message>
      <location filename="../processing/alg_export_training.py" line="20" />
      <source>Data</source>
      <translation>Données</translation>
    </message>
    <message>
      <location filename="../processing/base.py" line="53" />
      <source>Pipeline</source>
      <translation>Chaîne de traitement</translation>
    </message>
  </context>
  <context>
    <name>SemregPlugin</name>
    <message>
      <location filename="../plugin.py" line="69" />
      <source>Semantic Registration</source>
      <translation>Recalage sémantique</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="70" />
      <source>Open the registration panel: inputs, stages, results.</source>
      <translation>Ouvrir le panneau de recalage : entrées, étapes, résultats.</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="72" />
      <source>Control points</source>
      <translation>Points d'appui</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="73" />
      <source>Open the control-point editor: pick, move and delete pairs on the map, residuals live.</source>
      <translation>Ouvrir l'éditeur de points d'appui : saisir, déplacer et supprimer des paires sur la carte, résidus en direct.</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="75" />
      <source>Install Python packages…</source>
      <translation>Installer les paquets Python…</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="76" />
      <source>Check and install the Python packages the plugin needs.</source>
      <translation>Vérifier et installer les paquets Python nécessaires à l'extension.</translation>
    </message>
    <message>
      <location filename="../plugin.py" line="98" />
      <source>Install packages…</source>
      <translation>Installer les paquets…</translation>
    </message>
  </context>
  <context>
    <name>SemregProvider</name>
    <message>
      <location filename="../processing/provider.py" line="34" />
      <source>Register, stage by stage (model)</source>
      <translation>Recalage, étape par étape (modèle)</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="54" />
      <source>needs the Python package {name}, which is not installed</source>
      <translation>a besoin du paquet Python {name}, qui n'est pas installé</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="56" />
      <source>cannot load a Python package ({error})</source>
      <translation>ne peut pas charger un paquet Python ({error})</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="59" />
      <source> (missing or unfit here: {names})</source>
      <translation> (manquants ou inadaptés ici : {names})</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="60" />
      <source>This algorithm {what}{also}. {hint}.</source>
      <translation>Cet algorithme {what}{also}. {hint}.</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="97" />
      <source>Semantic registration</source>
      <translation>Recalage sémantique</translation>
    </message>
    <message>
      <location filename="../processing/provider.py" line="100" />
      <source>Semantic registration of MLS point clouds to UAV orthophotos</source>
      <translation>Recalage sémantique de nuages de points MLS sur des orthophotos de drone</translation>
    </message>
  </context>
  <context>
    <name>SyntheticSceneAlgorithm</name>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="16" />
      <source>Synthetic road scene (demo data)</source>
      <translation>Scène routière synthétique (données de démonstration)</translation>
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="18" />
      <source>Writes a synthetic street scene with known truth into a folder: a UAV RGB orthophoto (GeoTIFF), an MLS point cloud (LAZ 1.4) misaligned by a known affine, the marking polygons with their class, the truth transform JSON, and control points (GeoPackage and QGIS Georeferencer .points). The same seed gives the same scene. Use it to try the pipeline, or to measure it against the truth. With 'Randomize' the seed also draws the layout, the marking standard, the surface, the occluders, both sensors' character and an affine misalignment from the ranges real roads span (README, Synthetic scenes).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="31" />
      <source>Random seed: the same seed gives the same scene and the same misalignment.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="31" />
      <source>Seed</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="33" />
      <source>Off: the demo's one style (Taiwanese markings, a four-way junction). On: the seed draws the layout (unless one is chosen), the marking standard, worn paint, surface, occluders, sensor character and x/y scales and shear of the misalignment.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="33" />
      <source>Randomize the world</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="37" />
      <source>Kind of road: 'random' lets the seed choose (with Randomize off, 'random' keeps the demo's four-way junction unless another layout is chosen).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="37" />
      <source>Layout</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="41" />
      <source>Metres across the main road (the scene is LENGTH × WIDTH); 40 with LENGTH 40 makes a 40 × 40 m junction.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="41" />
      <source>Scene width across the road (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="45" />
      <source>Length of the main road. An intersection comes every 150 m (at least one). 80 m makes a demo scene; several hundred metres a benchmark corridor.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="45" />
      <source>Road length (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="49" />
      <source>Ground sampling distance of the orthophoto, in metres.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="49" />
      <source>Ortho cell size (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="53" />
      <source>Projected CRS of all outputs (metres). Default TWD97 / TM2 (EPSG:3826).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="53" />
      <source>CRS</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="55" />
      <source>Ground point density 1–3 m beside the survey vehicle; it falls with range.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="55" />
      <source>Point density beside the vehicle (pts/m²)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="59" />
      <source>Largest horizontal shift of the point cloud (the POS error). The drawn shift lies between half of it and all of it.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="59" />
      <source>Maximum shift (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="63" />
      <source>Largest rotation of the point cloud about the scene centre, in degrees.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="63" />
      <source>Maximum rotation (°)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="67" />
      <source>Largest scale error, in parts per million (3000 = 3 per mille).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="67" />
      <source>Maximum scale error (ppm)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="71" />
      <source>Largest difference between the x and y scales of the misalignment, in ppm. Empty: 0, or 2000 with Randomize on.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="71" />
      <source>Maximum x/y scale difference (ppm)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="76" />
      <source>Largest shear k of the misalignment A = R·[[sx, k], [0, sy]]. Empty: 0, or 0.002 with Randomize on.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="76" />
      <source>Maximum shear</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="80" />
      <source>Slow drift added along the trajectory (east component, metres per 100 m driven); the truth transform then holds only on average.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="80" />
      <source>Drift east per 100 m (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="84" />
      <source>North component of the drift, metres per 100 m driven.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="84" />
      <source>Drift north per 100 m (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="87" />
      <source>Number of marking corners written as control points; every third is a check point.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="87" />
      <source>Control points</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="90" />
      <source>Standard deviation of the noise on each control point's two ends, per axis.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="90" />
      <source>Picking noise (m)</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="95" />
      <source>Map X of the scene's lower-left corner, in the chosen CRS.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="95" />
      <source>Scene origin X</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="98" />
      <source>Map Y of the scene's lower-left corner, in the chosen CRS.</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="98" />
      <source>Scene origin Y</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="101" />
      <source>Folder that receives the scene's files (created if missing).</source>
      <translation type="unfinished" />
    </message>
    <message>
      <location filename="../processing/alg_synthetic_scene.py" line="101" />
      <source>Output folder</source>
      <translation type="unfinished" />
    </message>
  </context>
</TS>
