"""Build the plugin ZIP the QGIS plugin repository accepts, and check it against its rules.

usage: python3 scripts/package.py [--output DIR]      (make package)
       python3 scripts/package.py --check ZIP

The ZIP holds one top folder, semantic_registration/, with the files git tracks under the
plugin's own paths (SHIPPED) plus the translations compiled from i18n/*.ts; tests, benches,
tools, docs and development files stay out. The version is metadata.txt's (the one place).
ONNX models are stored LZMA-compressed, tuned for 4-byte floats: 24.9 MB with deflate, 23.8
with these, which keeps the ZIP under the repository's 25 MB (QGIS unpacks plugin ZIPs with
Python's zipfile, which reads LZMA; so does the repository's validator).
"""
import contextlib
import lzma
import struct
import argparse
import configparser
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAME = "semantic_registration"
# what a user's QGIS needs: the plugin shell, engine, models, icons, licences
SHIPPED = ("__init__.py", "plugin.py", "metadata.txt", "LICENSE", "README.md",
           "requirements.txt", "core/", "processing/", "ui/", "installer/", "models/",
           "icons/")
# the plugin repository's rules (plugins.qgis.org validator) and ours
MAX_BYTES = 25_000_000
REQUIRED_METADATA = ("name", "description", "version", "qgisMinimumVersion", "author", "email",
                     "about", "tracker", "repository")
OUR_METADATA = ("homepage", "tags", "qgisMaximumVersion", "changelog", "icon",
                "hasProcessingProvider")
FORBIDDEN_DIRS = ("__MACOSX", ".git", "__pycache__", "tests", "bench", "tools", "docs",
                  "scripts", ".ci")
FORBIDDEN_FILES = re.compile(r"(\.pyc$|\.ts$|^\.|/\.|Makefile$|pytest\.ini$|ruff\.toml$|"
                             r"requirements-dev\.txt$)")


def metadata(path=None, text=None):
    """metadata.txt's [general] keys (of the checkout, or of `text`)."""
    path = path or os.path.join(REPO, "metadata.txt")
    parser = configparser.ConfigParser(interpolation=None)
    parser.optionxform = str
    if text is None:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    parser.read_string(text)
    return dict(parser.items("general"))


def version():
    return metadata()["version"]


def tracked_files():
    """Files git tracks under SHIPPED (a clean list: nothing generated, nothing local)."""
    out = subprocess.run(["git", "-C", REPO, "ls-files", "-z"], capture_output=True,
                         check=True).stdout.decode("utf-8")
    files = [f for f in out.split("\0") if f]
    return sorted(f for f in files if any(f == s or (s.endswith("/") and f.startswith(s))
                                          for s in SHIPPED)
                  and os.path.isfile(os.path.join(REPO, f)))


def lrelease():
    for candidate in ("lrelease", "/usr/lib/qt5/bin/lrelease", "lrelease-qt5",
                      "/usr/lib/qt6/bin/lrelease"):
        found = shutil.which(candidate)
        if found:
            return found
    raise SystemExit("package: lrelease not found; install qttools5-dev-tools "
                     "(scripts/setup.sh does)")


def compile_translations(folder):
    """i18n/*.ts → folder/i18n/*.qm; returns the .qm paths relative to folder."""
    out = []
    src = os.path.join(REPO, "i18n")
    for ts in sorted(os.listdir(src)) if os.path.isdir(src) else []:
        if not ts.endswith(".ts"):
            continue
        qm = os.path.join("i18n", ts[:-3] + ".qm")
        os.makedirs(os.path.join(folder, "i18n"), exist_ok=True)
        subprocess.run([lrelease(), "-silent", os.path.join(src, ts), "-qm",
                        os.path.join(folder, qm)], check=True)
        out.append(qm)
    return out


class FloatLZMACompressor(zipfile.LZMACompressor):
    """zipfile's LZMA member compressor with settings for arrays of 4-byte floats (no literal
    context, 4-byte alignment): the ONNX weights are float32 holding fp16 values. The settings
    travel in the member's LZMA header, so any LZMA-aware unzip reads it."""

    FILTER = {"id": lzma.FILTER_LZMA1, "preset": 9, "lc": 0, "lp": 2, "pb": 2}

    def _init(self):
        props = lzma._encode_filter_properties(self.FILTER)
        self._comp = lzma.LZMACompressor(lzma.FORMAT_RAW, filters=[self.FILTER])
        return struct.pack("<BBH", 9, 4, len(props)) + props


@contextlib.contextmanager
def _float_lzma():
    # zipfile has no parameter for LZMA settings: swap its compressor class while writing
    saved = zipfile.LZMACompressor
    zipfile.LZMACompressor = FloatLZMACompressor
    try:
        yield
    finally:
        zipfile.LZMACompressor = saved


def build(output_dir):
    """Write dist/semantic_registration.<version>.zip; returns its path."""
    os.makedirs(output_dir, exist_ok=True)
    target = os.path.join(output_dir, f"{NAME}.{version()}.zip")
    with tempfile.TemporaryDirectory() as tmp:
        qms = compile_translations(tmp)
        part = target + ".part"
        with _float_lzma(), zipfile.ZipFile(part, "w") as zf:
            for rel in tracked_files():
                method = zipfile.ZIP_LZMA if rel.endswith(".onnx") else zipfile.ZIP_DEFLATED
                zf.write(os.path.join(REPO, rel), f"{NAME}/{rel}", compress_type=method)
            for rel in qms:
                zf.write(os.path.join(tmp, rel), f"{NAME}/{rel}",
                         compress_type=zipfile.ZIP_DEFLATED)
        os.replace(part, target)   # a failed build leaves no half-written ZIP
    return target


def check(path):
    """Rule violations of a plugin ZIP (empty when it passes)."""
    bad = []
    if os.path.getsize(path) > MAX_BYTES:
        bad.append(f"{os.path.getsize(path)} bytes: over the repository's {MAX_BYTES}")
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        if zf.testzip() is not None:
            bad.append("a member fails its CRC check")
        tops = {n.split("/")[0] for n in names}
        if tops != {NAME}:
            bad.append(f"top folders {sorted(tops)}: expected only {NAME}/")
        for n in names:
            inner = n.split("/", 1)[1] if "/" in n else n
            if ".." in n or n.startswith("/"):
                bad.append(f"{n}: path information")
            if any(d in FORBIDDEN_DIRS for d in inner.split("/")[:-1]):
                bad.append(f"{n}: a development folder")
            elif FORBIDDEN_FILES.search(inner):
                bad.append(f"{n}: a development or compiled file")
        for required in ("__init__.py", "metadata.txt", "LICENSE", "requirements.txt"):
            if f"{NAME}/{required}" not in names:
                bad.append(f"{required} is missing")
        if f"{NAME}/metadata.txt" not in names:
            return bad
        meta = metadata(text=zf.read(f"{NAME}/metadata.txt").decode("utf-8"))
        for key in REQUIRED_METADATA + OUR_METADATA:
            if not meta.get(key, "").strip():
                bad.append(f"metadata.txt lacks {key}")
        for key in ("tracker", "repository", "homepage"):
            if not re.match(r"^https?://[^/\s]+", meta.get(key, "")):
                bad.append(f"metadata.txt {key} is no web address")
        if "/" in meta.get("author", ""):
            bad.append("metadata.txt author holds a slash")
        if meta.get("icon") and f"{NAME}/{meta['icon']}" not in names:
            bad.append(f"the icon {meta['icon']} is not in the ZIP")
        if not os.path.basename(path).startswith(f"{NAME}.{meta.get('version')}."):
            bad.append(f"{os.path.basename(path)} does not carry version {meta.get('version')}")
        if not any(n.endswith(".qm") for n in names):
            bad.append("no compiled translation (.qm)")
        if f"{NAME}/models/manifest.json" in names:
            manifest = json.loads(zf.read(f"{NAME}/models/manifest.json"))
            for model in manifest["models"]:
                for rel in [model["file"], *model.get("licence_files", [])]:
                    if f"{NAME}/models/{rel}" not in names:
                        bad.append(f"models/{rel} (in the manifest) is not in the ZIP")
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=os.path.join(REPO, "dist"))
    ap.add_argument("--check", metavar="ZIP")
    args = ap.parse_args(argv)
    path = args.check or build(args.output)
    bad = check(path)
    with zipfile.ZipFile(path) as zf:
        n = len(zf.namelist())
    print(f"package: {path}: {n} files, {os.path.getsize(path) / 1e6:.1f} MB")
    for line in bad:
        print(f"package: {line}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
