"""semreg:syntheticscene's RANDOMIZE and LAYOUT parameters reach the generator."""
import json
from pathlib import Path

from semantic_registration.core.synthetic.style import LAYOUTS


def test_randomized_layout_through_processing(semreg_provider, tmp_path):
    import processing

    alg = semreg_provider.algorithm("syntheticscene")
    assert alg.LAYOUT_OPTIONS == ("random",) + LAYOUTS
    result = processing.run("semreg:syntheticscene",
                            {"SEED": 4, "LENGTH": 34, "WIDTH": 34, "CELL_SIZE": 0.05,
                             "DENSITY": 150, "RANDOMIZE": True,
                             "LAYOUT": alg.LAYOUT_OPTIONS.index("roundabout"),
                             "OUTPUT_FOLDER": str(tmp_path)})
    scene = json.loads((Path(result["OUTPUT_FOLDER"]) / "scene.json").read_text())
    assert scene["params"]["randomize"] is True and scene["params"]["width"] == 34
    assert scene["style"]["layout"] == "roundabout"
    assert scene["misalignment"]["decomposition"]["shear"] != 0.0


def test_randomize_off_keeps_the_demo_style(semreg_provider, tmp_path):
    import processing

    result = processing.run("semreg:syntheticscene",
                            {"SEED": 2, "LENGTH": 30, "CELL_SIZE": 0.05, "DENSITY": 150,
                             "OUTPUT_FOLDER": str(tmp_path)})
    scene = json.loads((Path(result["OUTPUT_FOLDER"]) / "scene.json").read_text())
    assert scene["params"]["randomize"] is False and scene["params"]["layout"] is None
    assert scene["style"]["layout"] == "four_way"
    assert scene["style"]["markings"]["family"] == "taiwan"
