"""Writes processing/models/register_chain.model3: the full registration as a Graphical
Modeler model chaining the stage algorithms, so users can open it in the Modeler and change it.

Run (headless) after changing a stage's parameters:
    QT_QPA_PLATFORM=offscreen .venv/bin/python tools/build_modeler_model.py
"""
import os
import sys

from qgis.core import (QgsApplication, QgsProcessing, QgsProcessingModelAlgorithm,
                       QgsProcessingModelChildAlgorithm,
                       QgsProcessingModelChildParameterSource as Source,
                       QgsProcessingModelOutput, QgsProcessingModelParameter,
                       QgsProcessingParameterMultipleLayers, QgsProcessingParameterRasterLayer)

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "processing",
                   "models", "register_chain.model3")


def child(model, child_id, alg_id, sources, values=None, outputs=None):
    """Add a child algorithm: sources map parameter → Source, values map → static value,
    outputs map the child's output name → model output name."""
    c = QgsProcessingModelChildAlgorithm(alg_id)
    c.setChildId(child_id)
    c.setDescription(child_id.replace("_", " "))
    for name, src in sources.items():
        c.addParameterSources(name, src if isinstance(src, list) else [src])
    for name, value in (values or {}).items():
        c.addParameterSources(name, [Source.fromStaticValue(value)])
    model_outputs = {}
    for child_output, label in (outputs or {}).items():
        out = QgsProcessingModelOutput(label, label)
        out.setChildId(child_id)
        out.setChildOutputName(child_output)
        model_outputs[label] = out
    c.setModelOutputs(model_outputs)
    model.addChildAlgorithm(c)


def build():
    from semantic_registration.core.segment.source import SENSORS

    # in QGIS 3.22 a model's name is also its id: keep it a plain word
    m = QgsProcessingModelAlgorithm("registerchain", "Models", "models")
    m.setHelpContent({"ALG_DESC": "The full registration as a chain of the stage algorithms "
                                  "(rasterize, segment both rasters, match, filter, estimate). "
                                  "Open it in the Graphical Modeler to change any stage."})
    ortho_param = QgsProcessingParameterRasterLayer("ortho", "Orthophoto (reference)")
    ortho_param.setHelp("The UAV orthophoto the point cloud is registered to.")
    clouds_param = QgsProcessingParameterMultipleLayers(
        "pointclouds", "Point clouds (LAS/LAZ)", QgsProcessing.SourceType.TypeFile)
    clouds_param.setHelp("One or more LAS/LAZ files of the drive, in the ortho's CRS.")
    m.addModelParameter(ortho_param, QgsProcessingModelParameter("ortho"))
    m.addModelParameter(clouds_param, QgsProcessingModelParameter("pointclouds"))
    ortho, clouds = Source.fromModelParameter("ortho"), Source.fromModelParameter("pointclouds")
    child(m, "rasterize", "semreg:rasterizepointcloud",
          {"POINTCLOUDS": clouds, "REFERENCE": ortho}, outputs={"OUTPUT": "Intensity raster"})
    intensity = Source.fromChildOutput("rasterize", "OUTPUT")
    child(m, "segment_ortho", "semreg:segmentmarkings", {"INPUT": ortho},
          {"SENSOR": SENSORS.index("ortho")}, {"POLYGONS": "Ortho markings"})
    child(m, "segment_intensity", "semreg:segmentmarkings", {"INPUT": intensity},
          {"SENSOR": SENSORS.index("intensity")}, {"POLYGONS": "Intensity markings"})
    semantic = {"REFERENCE_SEMANTIC": Source.fromChildOutput("segment_ortho", "OUTPUT"),
                "TARGET_SEMANTIC": Source.fromChildOutput("segment_intensity", "OUTPUT")}
    child(m, "match", "semreg:matchfeatures", {"REFERENCE": ortho, "TARGET": intensity,
                                               **semantic})
    child(m, "filter", "semreg:filtermatches",
          {"INPUT": Source.fromChildOutput("match", "OUTPUT")},
          outputs={"KEPT": "Kept matches", "REJECTED": "Rejected matches"})
    child(m, "estimate", "semreg:estimatetransform",
          {"INPUT": Source.fromChildOutput("filter", "KEPT"), "TARGET": intensity, **semantic},
          outputs={"TRANSFORM": "Transform JSON", "RESIDUALS": "Residual vectors",
                   "POINTS": "Georeferencer points"})
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    assert m.toFile(OUT), f"could not write {OUT}"
    print(f"wrote {OUT}")


if __name__ == "__main__":
    app = QgsApplication([], False)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    from processing.core.Processing import Processing

    Processing.initialize()
    from semantic_registration.processing.provider import SemregProvider

    QgsApplication.processingRegistry().addProvider(SemregProvider())
    build()
    app.exitQgis()
