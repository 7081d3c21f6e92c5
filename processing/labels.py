"""Readable names for the options of the enum parameters. The algorithms keep their keys (the
option's index is what they read, and what scripts pass); the Processing dialog, qgis_process
help and the dock show `label (key)`, so a script writer still sees the key."""
from qgis.PyQt.QtCore import QCoreApplication

# parameter name → {option key → label}; options not listed show their key alone
LABELS = {
    "GROUND": {"csf": "Cloth simulation filter", "classification": "Class 2 of the files",
               "none": "Every point"},
    "METHOD": {"xfeat_lighterglue": "XFeat + LighterGlue (fast)",
               "aliked_lightglue": "ALIKED + LightGlue (accurate)",
               "sift_flann": "SIFT + FLANN (classical)",
               "rootsift_flann": "RootSIFT + FLANN (classical)",
               "custom_onnx": "Your ONNX detector and matcher"},
    "MODEL": {"auto": "Automatic: affine where the matches show it, else similarity",
              "affine": "Affine (6 parameters)", "similarity": "Similarity (4 parameters)",
              "translation": "Translation (2 parameters)"},
    "SEGMENTATION": {"classical": "Classical (no training needed)",
                     "onnx": "YOLO-seg ONNX models",
                     "learned": "Shipped markings network (U-Net)"},
    "MATCH_ON": {"semantic": "Marking rasters", "original": "Original rasters"},
    "SENSOR": {"ortho": "Orthophoto (RGB)", "intensity": "Point-cloud intensity"},
    "STATISTIC": {"mean": "Mean", "max": "Maximum", "median": "Median"},
    "NORMALIZE": {"none": "Keep as measured (float)", "uint8": "Stretch to 8 bits",
                  "uint16": "Stretch to 16 bits"},
}


def option_label(param, key):
    """`Label (key)` of option `key` of enum parameter `param` (the key alone if unlisted)."""
    label = LABELS.get(param, {}).get(key)
    if label is None:
        return key
    return f"{QCoreApplication.translate('OptionLabels', label)} ({key})"


def option_key(param, text):
    """The key of an option from its label (or the key itself)."""
    for key in LABELS.get(param, {}):
        if text in (key, option_label(param, key)):
            return key
    return text
