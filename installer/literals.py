"""Constants of a module read from its source, for when it cannot be imported yet (a package
it needs is missing): the plugin still shows its algorithms' names and the run's file names."""
import ast
import os

PLUGIN_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def module_constants(relpath, names, class_name=None):
    """{name: value} of the literal assignments `names` at the top of the plugin module
    `relpath` (or in its class `class_name`); names that are not literals are left out."""
    with open(os.path.join(PLUGIN_DIR, relpath), encoding="utf-8") as fh:
        body = ast.parse(fh.read()).body
    if class_name is not None:
        body = next((n.body for n in body if isinstance(n, ast.ClassDef)
                     and n.name == class_name), [])
    out = {}
    for node in body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and \
                isinstance(node.targets[0], ast.Name) and node.targets[0].id in names:
            try:
                out[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return out
