"""A model's labels → the plugin's class table.

A class-map file is a JSON object whose keys are the model's label names (or their ids, as
strings) and whose values are the plugin's class names (or ids); null drops a label, and
labels the file does not mention are dropped too. Without a file, labels named like the
plugin's classes map to them.
"""
import json
import os

from ..classes import BY_ID, BY_NAME
from ..errors import InputError, ModelError


def resolve_class_map(names, path=None, model=""):
    """{model class index: plugin class id} for a model's `names` {index: label}."""
    if path is None:
        mapping = {i: BY_NAME[n].id for i, n in names.items() if n in BY_NAME}
        if not mapping:
            raise ModelError(f"model {model}: none of its labels ({_list(names)}) is a class of "
                             f"the plugin; give a class map (JSON: label → class name)")
        return mapping
    doc = _read(path)
    index = {n: i for i, n in names.items()}
    mapping = {}
    for key, value in doc.items():
        i = index.get(key, int(key) if key.lstrip("-").isdigit() else None)
        if i not in names:
            raise InputError(f"class map {path}: {key!r} is not a label of model {model} "
                             f"(its labels: {_list(names)})")
        if value is not None:
            mapping[i] = _class_id(path, key, value)
    return mapping


def _read(path):
    if not os.path.isfile(path):
        raise InputError(f"class map {path} does not exist")
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as exc:
        raise InputError(f"class map {path} is not readable JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise InputError(f"class map {path} must be a JSON object: model label → class name")
    return doc


def _class_id(path, key, value):
    if isinstance(value, str) and value in BY_NAME:
        return BY_NAME[value].id
    if isinstance(value, int) and not isinstance(value, bool) and value in BY_ID:
        return value
    raise InputError(f"class map {path}: {key!r} maps to {value!r}, which is not a class of the "
                     f"plugin (one of {', '.join(BY_NAME)}, or null to drop it)")


def _list(names):
    return ", ".join(f"{i}: {n}" for i, n in sorted(names.items()))
