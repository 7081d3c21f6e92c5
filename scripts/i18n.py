"""Keep the translation sources i18n/*.ts current with the plugin's strings (make ts).

usage: python3 scripts/i18n.py [--check] [--new LANG]

pylupdate does not see the strings this plugin translates indirectly (an algorithm's DISPLAY,
GROUP and HELP go through self.tr(self.DISPLAY); parameter help through addHelpedParameter), so
this reads the source with ast. It collects, with Qt's context for each:
  QCoreApplication.translate("Context", "text")
  tr("text") in a module whose tr() translates in one fixed context
  self.tr("text"), and DISPLAY / GROUP / HELP and parameter help in class C (context C)
  the values of processing/labels.py LABELS ("OptionLabels") and of MODEL_NAMES
Existing translations are kept; strings no longer in the code are dropped. --check exits 1,
naming them, when a .ts lacks strings of the code (the test suite runs it).
"""
import argparse
import ast
import os
import sys
import xml.etree.ElementTree as ET

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
I18N = os.path.join(REPO, "i18n")
SOURCES = ("__init__.py", "plugin.py", "processing", "ui", "installer")
CLASS_STRINGS = ("DISPLAY", "GROUP", "HELP")
HELP_CALLS = ("p", "addHelpedParameter")
DICT_CONTEXTS = {"LABELS": "OptionLabels", "MODEL_NAMES": "SemregProvider"}


def python_files():
    for entry in SOURCES:
        path = os.path.join(REPO, entry)
        if os.path.isfile(path):
            yield path
        for root, _, names in os.walk(path):
            yield from (os.path.join(root, n) for n in sorted(names) if n.endswith(".py"))


def _text(node):
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _is_translate(call):
    f = call.func
    return isinstance(f, ast.Attribute) and f.attr == "translate" and len(call.args) >= 2


def _module_context(tree):
    """The fixed context of a module-level `def tr(text): return ...translate("Ctx", text)`."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name == "tr":
            for sub in ast.walk(node):
                if isinstance(sub, ast.Call) and _is_translate(sub) and _text(sub.args[0]):
                    return _text(sub.args[0])
    return None


def _dict_values(node):
    """String values of a (nested) dict literal."""
    if isinstance(node, ast.Dict):
        for v in node.values:
            yield from _dict_values(v)
    elif _text(node):
        yield _text(node)


def extract_file(path):
    """[(context, text, line)] of one file."""
    with open(path, encoding="utf-8") as fh:
        tree = ast.parse(fh.read(), path)
    module_ctx = _module_context(tree)
    out = []

    def visit(node, cls):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, child.name)
                continue
            if cls and isinstance(child, ast.Assign) and isinstance(node, ast.ClassDef):
                for t in child.targets:
                    if isinstance(t, ast.Name) and t.id in CLASS_STRINGS and _text(child.value):
                        # groups are shared by the algorithms: one context (base.group)
                        ctx = "SemregAlgorithm" if t.id == "GROUP" else cls
                        out.append((ctx, _text(child.value), child.lineno))
            if isinstance(child, ast.Assign) and cls is None:
                for t in child.targets:
                    if isinstance(t, ast.Name) and t.id in DICT_CONTEXTS:
                        out.extend((DICT_CONTEXTS[t.id], v, child.lineno)
                                   for v in _dict_values(child.value))
            if isinstance(child, ast.Call):
                f = child.func
                if _is_translate(child) and _text(child.args[0]) and _text(child.args[1]):
                    out.append((_text(child.args[0]), _text(child.args[1]), child.lineno))
                elif isinstance(f, ast.Name) and f.id == "tr" and module_ctx and child.args \
                        and _text(child.args[0]):
                    out.append((module_ctx, _text(child.args[0]), child.lineno))
                elif isinstance(f, ast.Attribute) and f.attr == "tr" and cls and child.args \
                        and _text(child.args[0]):
                    out.append((cls, _text(child.args[0]), child.lineno))
                name = f.id if isinstance(f, ast.Name) else getattr(f, "attr", None)
                if name in HELP_CALLS and cls and len(child.args) >= 2 and _text(child.args[1]):
                    out.append((cls, _text(child.args[1]), child.lineno))
            visit(child, cls)

    visit(tree, None)
    return out


def extract():
    """{context: {text: (file, line)}} of the whole plugin."""
    found = {}
    for path in python_files():
        rel = os.path.relpath(path, REPO)
        for ctx, text, line in extract_file(path):
            found.setdefault(ctx, {}).setdefault(text, (rel, line))
    return found


def read_ts(path):
    """{(context, source): translation} of a .ts file ('' when unfinished)."""
    done = {}
    for ctx in ET.parse(path).getroot().iter("context"):
        name = ctx.findtext("name")
        for msg in ctx.iter("message"):
            tr = msg.find("translation")
            done[(name, msg.findtext("source"))] = (tr.text or "") if tr is not None else ""
    return done


def write_ts(path, language, messages, translations):
    root = ET.Element("TS", version="2.1", language=language)
    for ctx in sorted(messages):
        c = ET.SubElement(root, "context")
        ET.SubElement(c, "name").text = ctx
        for text, (rel, line) in sorted(messages[ctx].items(), key=lambda kv: kv[1]):
            m = ET.SubElement(c, "message")
            ET.SubElement(m, "location", filename=f"../{rel}", line=str(line))
            ET.SubElement(m, "source").text = text
            done = translations.get((ctx, text), "")
            t = ET.SubElement(m, "translation")
            if done:
                t.text = done
            else:
                t.set("type", "unfinished")
    ET.indent(root)
    tmp = path + ".part"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write('<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE TS>\n')
        fh.write(ET.tostring(root, encoding="unicode") + "\n")
    os.replace(tmp, path)


def ts_files():
    return sorted(os.path.join(I18N, n) for n in os.listdir(I18N) if n.endswith(".ts")) \
        if os.path.isdir(I18N) else []


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="report, change nothing")
    ap.add_argument("--new", metavar="LANG", help="start i18n/semantic_registration_LANG.ts")
    args = ap.parse_args(argv)
    messages = extract()
    wanted = {(c, t) for c, texts in messages.items() for t in texts}
    paths = ts_files()
    if args.new:
        os.makedirs(I18N, exist_ok=True)
        paths.append(os.path.join(I18N, f"semantic_registration_{args.new}.ts"))
    status = 0
    for path in paths:
        have = read_ts(path) if os.path.exists(path) else {}
        missing = wanted - set(have)
        if args.check:
            for ctx, text in sorted(missing):
                print(f"{os.path.relpath(path, REPO)} lacks [{ctx}] {text!r}", file=sys.stderr)
            status |= bool(missing)
            continue
        language = os.path.basename(path)[len("semantic_registration_"):-3]
        write_ts(path, language, messages, have)
        done = sum(1 for k in wanted if have.get(k))
        print(f"i18n: {os.path.relpath(path, REPO)}: {len(wanted)} strings, {done} translated")
    return status


if __name__ == "__main__":
    sys.exit(main())
