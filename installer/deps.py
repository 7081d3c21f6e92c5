"""The plugin's Python packages: which are there, read from requirements.txt, importing none.

QGIS loads this before anything else of the plugin, so it uses the standard library only: no
optional package, no qgis. It also runs as a script under the Python QGIS runs (the installer
calls it so, because the running QGIS already holds its own modules):

    python deps.py plan [--exclude FOLDER]   JSON: the requirement lines to install, pip options,
                                             and constraints that keep QGIS's numpy
    python deps.py finish STAGING            prune copies of packages QGIS already has, then
                                             import every module from STAGING; JSON report
"""
import importlib.machinery
import importlib.metadata
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass

PLUGIN_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REQUIREMENTS = os.path.join(PLUGIN_DIR, "requirements.txt")
PLUGIN_NAME = "semantic_registration"
INSTALLER_HINT = ("install them with Plugins → Semantic Registration → Install Python packages "
                  "(the plugin's installer), or see the README's “Install into desktop QGIS”")
# GDAL's and QGIS's Python modules are built against the numpy QGIS brings: never replace it
KEEP = ("numpy",)
OPENMP_GLOB = "cloth_simulation_filter.libs/libgomp*"   # where core.rasterize.ground looks

_LINE = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(\[[^\]]*\])?\s*([^#;]*?)\s*(#.*)?$")
_SPEC = re.compile(r"^(~=|==|!=|<=|>=|<|>)\s*([0-9][0-9A-Za-z.*+!-]*)$")


@dataclass(frozen=True)
class Requirement:
    """One line of requirements.txt: `name[extras] specifiers  # import: module, module`."""
    name: str
    specifier: str
    modules: tuple
    line: str          # what pip is given


@dataclass(frozen=True)
class Status:
    requirement: Requirement
    version: object    # version string found; '' when the module is there without metadata
    ok: bool
    detail: str        # why it is not ok ('' when ok)

    def message(self):
        return f"{self.requirement.name}: {self.detail}" if self.detail else \
            f"{self.requirement.name} {self.version or '(version unknown)'}"


def parse_requirements(path=REQUIREMENTS):
    """(requirements, pip option lines) of a requirements file."""
    reqs, options = [], []
    with open(path, encoding="utf-8") as fh:
        for raw in fh:
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            if text.startswith("-"):
                options.append(text.split("#")[0].strip())
                continue
            m = _LINE.match(text)
            if m is None:
                raise ValueError(f"{path}: cannot read the requirement line {text!r}")
            name, extras, spec, comment = m.groups()
            mods = re.search(r"import:\s*([\w., ]+)", comment or "")
            modules = tuple(s.strip() for s in mods.group(1).split(",")) if mods else \
                (name.replace("-", "_"),)
            line = f"{name}{extras or ''}{spec}".strip()
            reqs.append(Requirement(name, spec.replace(" ", ""), modules, line))
    return reqs, options


def _release(version):
    """Leading numeric components of a version ('2.1.0rc1' → (2, 1, 0))."""
    parts = []
    for piece in version.split("."):
        m = re.match(r"\d+", piece)
        if m is None:
            break
        parts.append(int(m.group()))
        if m.end() < len(piece):   # a pre/post/local tail ends the release part
            break
    return tuple(parts)


def _cmp(a, b):
    n = max(len(a), len(b))
    a, b = a + (0,) * (n - len(a)), b + (0,) * (n - len(b))
    return (a > b) - (a < b)


def satisfies(version, specifier):
    """Whether `version` meets a specifier such as '>=2.5,<2.7' (release numbers only)."""
    have = _release(version)
    for clause in filter(None, specifier.split(",")):
        m = _SPEC.match(clause.strip())
        if m is None:
            raise ValueError(f"cannot read the version range {clause!r}")
        op, want = m.groups()
        if want.endswith(".*"):
            prefix = _release(want[:-2])
            same = have[:len(prefix)] == prefix
            if (op == "==" and not same) or (op == "!=" and same):
                return False
            continue
        c = _cmp(have, _release(want))
        ok = {"==": c == 0, "!=": c != 0, "<=": c <= 0, ">=": c >= 0, "<": c < 0,
              ">": c > 0}.get(op)
        if op == "~=":
            w = _release(want)
            ok = c >= 0 and have[:len(w) - 1] == w[:-1]
        if not ok:
            return False
    return True


def _search_path(exclude=None):
    drop = {os.path.normcase(os.path.abspath(p)) for p in (exclude or [])}
    return [p for p in sys.path if os.path.normcase(os.path.abspath(p or ".")) not in drop]


def _distribution(name, path):
    found = list(importlib.metadata.distributions(name=name, path=path))
    if not found:  # names in metadata may use '_' or '.' for '-'
        alt = re.sub(r"[-_.]+", "_", name)
        found = [d for d in importlib.metadata.distributions(path=path)
                 if re.sub(r"[-_.]+", "_", d.metadata["Name"] or "").lower() == alt.lower()]
    return found[0] if found else None


def _module_found(module, path):
    """Whether a top-level module can be imported from `path`, without importing it."""
    return any(importlib.machinery.PathFinder.find_spec(module, [p]) is not None
               for p in path if os.path.isdir(p or "."))


def bundled_geos(dist):
    """Files of a shapely distribution that are its own GEOS library (PyPI wheels have them)."""
    return [str(f) for f in (dist.files or []) if re.search(r"[\\/]libgeos", str(f))]


def bundled_openmp(dist):
    """The OpenMP runtime files of the cloth-simulation-filter wheel (Linux: libgomp)."""
    return [str(f) for f in (dist.files or [])
            if re.search(r"cloth_simulation_filter\.libs[\\/]libgomp", str(f))]


def status(req, path=None):
    """The Status of one requirement on `path` (default sys.path)."""
    path = sys.path if path is None else path
    dist = _distribution(req.name, path)
    if dist is None:
        missing = [m for m in req.modules if not _module_found(m, path)]
        if missing:
            return Status(req, None, False, "missing")
        # a distribution's package without pip metadata (some distro builds): accept it
        return Status(req, "", True, "")
    version = dist.version
    if not satisfies(version, req.specifier):
        return Status(req, version, False, f"{version} is outside the tested range "
                                           f"{req.specifier}")
    if req.name.lower() == "shapely" and sys.platform.startswith("linux") and bundled_geos(dist):
        # two GEOS libraries in one process: shapely's calls resolve into QGIS's copy
        return Status(req, version, False, f"{version} is a PyPI wheel with its own GEOS, "
                                           "which clashes with the GEOS QGIS has loaded; it "
                                           "must be built from source against the system's "
                                           "GEOS")
    if req.name.lower() == "cloth-simulation-filter" and sys.platform.startswith("linux") \
            and not bundled_openmp(dist):
        # core.rasterize.ground sets this library to one thread; without it CSF's threads race
        return Status(req, version, False, f"{version} has no bundled OpenMP library "
                                           f"({OPENMP_GLOB}), so ground filtering could not be "
                                           "kept to one thread and repeatable")
    return Status(req, version, True, "")


def check(path=None, requirements=REQUIREMENTS):
    """Status of every requirement (on `path`, default sys.path)."""
    return [status(r, path) for r in parse_requirements(requirements)[0]]


def problems(path=None, requirements=REQUIREMENTS):
    return [s for s in check(path, requirements) if not s.ok]


def problem_text(statuses):
    """One sentence naming what is missing or unfit, and the way to fix it."""
    return ("Python packages missing or unfit: " + "; ".join(s.message() for s in statuses)
            + ". " + INSTALLER_HINT[0].upper() + INSTALLER_HINT[1:] + ".")


def module_requirement(module, requirements=REQUIREMENTS):
    """The requirement that provides top-level `module` (None if not ours)."""
    top = module.split(".")[0]
    for req in parse_requirements(requirements)[0]:
        if top in req.modules:
            return req
    return None


# ---- the plugin's package folder inside the QGIS profile ---------------------------------

def packages_folder(profile_dir):
    """Where the installer puts packages: inside the profile, one folder per Python version
    (compiled modules are built for one)."""
    tag = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    return os.path.join(profile_dir, PLUGIN_NAME, tag)


def activate(profile_dir):
    """Put the plugin's package folder first on sys.path (before QGIS's site packages, so it
    wins over an older distro copy); the folder holds no numpy (see finish)."""
    folder = packages_folder(profile_dir)
    _remove_leftovers(folder)
    if os.path.isdir(folder) and folder not in sys.path:
        sys.path.insert(0, folder)
        importlib.invalidate_caches()
    return folder


def _remove_leftovers(folder):
    # an old folder that could not be removed while its libraries were loaded (Windows)
    old = folder + ".old"
    if os.path.isdir(old):
        shutil.rmtree(old, ignore_errors=True)


def python_executable():
    """The Python interpreter of this QGIS. Inside QGIS sys.executable is QGIS itself, or
    whatever `python3` came first on PATH (an embedded Python guesses it so): the interpreter
    in sys.exec_prefix is the one QGIS runs."""
    version = f"{sys.version_info[0]}.{sys.version_info[1]}"
    for candidate in (os.path.join(sys.exec_prefix, "bin", f"python{version}"),   # Linux
                      os.path.join(sys.exec_prefix, "bin", "python3"),            # macOS app
                      os.path.join(sys.exec_prefix, "python.exe"),                # OSGeo4W
                      os.path.join(sys.exec_prefix, "python3.exe")):
        if os.path.isfile(candidate):
            return candidate
    exe = sys.executable
    if os.path.basename(exe).lower().startswith("python"):
        return exe
    return shutil.which(f"python{version}") or shutil.which("python3") or exe


# ---- steps the installer runs under QGIS's Python ----------------------------------------

def plan(exclude=None, requirements=REQUIREMENTS):
    """What pip must install: the unfit requirements' lines, the pip options that apply here,
    and constraints that pin numpy to the one this Python has."""
    path = _search_path(exclude)
    todo = [s.requirement for s in check(path, requirements) if not s.ok]
    _, options = parse_requirements(requirements)
    if not sys.platform.startswith("linux"):
        # only Linux loads two GEOS copies into one process; elsewhere the wheel is fine
        options = [o for o in options if not o.startswith("--no-binary")]
    constraints = []
    for name in KEEP:
        dist = _distribution(name, path)
        if dist is not None:
            constraints.append(f"{name}=={dist.version}")
    return {"install": [r.line for r in todo], "options": options if todo else [],
            "constraints": constraints, "python": sys.executable}


def _remove_distribution(staging, dist):
    """Remove a distribution pip put into `staging`, file by file from its RECORD. Only paths
    inside `staging` are touched (a RECORD also lists scripts as ../../bin/...)."""
    root = os.path.realpath(staging)
    tops = set()
    for f in dist.files or []:
        target = os.path.realpath(os.path.join(root, str(f)))
        if not target.startswith(root + os.sep):
            continue
        tops.add(os.path.relpath(target, root).split(os.sep)[0])
        if os.path.isfile(target):
            os.remove(target)
    for top in tops:   # the package folders, the .dist-info, *.libs: empty of its files now
        full = os.path.join(root, top)
        if os.path.isdir(full) and (top.endswith((".dist-info", ".libs")) or
                                    _only_caches(full)):
            shutil.rmtree(full, ignore_errors=True)


def _only_caches(folder):
    """Whether `folder` holds no file but compiled caches (what is left of a removed package)."""
    return not any(n for _, _, names in os.walk(folder) for n in names
                   if not n.endswith(".pyc"))


def finish(staging, requirements=REQUIREMENTS):
    """After `pip install --target staging`: drop what this Python already has in the same
    version (pip --target copies every dependency, numpy included), then import every
    module of every requirement from `staging` first, in a fresh process."""
    outside = _search_path([staging])
    pruned = []
    for dist in list(importlib.metadata.distributions(path=[staging])):
        name = dist.metadata["Name"]
        if not name:   # a stray folder without metadata: not pip's to judge
            continue
        have = _distribution(name, outside)
        if have is not None and (have.version == dist.version or name.lower() in KEEP):
            pruned.append(f"{name} {dist.version}")
            _remove_distribution(staging, dist)
    reqs, _ = parse_requirements(requirements)
    modules = [m for r in reqs for m in r.modules]
    code = ("import importlib, json, sys\n"
            f"sys.path.insert(0, {staging!r})\n"
            "bad = {}\n"
            f"for m in {modules!r}:\n"
            "    try:\n        importlib.import_module(m)\n"
            "    except Exception as e:\n        bad[m] = f'{type(e).__name__}: {e}'\n"
            "import numpy\n"
            "print(json.dumps({'failed': bad, 'numpy': numpy.__version__,"
            " 'numpy_from': numpy.__file__}))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    try:
        report = json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        report = {"failed": {"python": (proc.stderr or proc.stdout).strip()[-2000:]}}
    path = [staging] + outside
    unfit = [s.message() for s in check(path, requirements) if not s.ok]
    report.update(pruned=pruned, unfit=unfit, ok=not report["failed"] and not unfit)
    return report


def _main(argv):
    if len(argv) >= 1 and argv[0] == "plan":
        exclude = argv[argv.index("--exclude") + 1:][:1] if "--exclude" in argv else []
        print(json.dumps(plan(exclude)))
    elif len(argv) == 2 and argv[0] == "finish":
        print(json.dumps(finish(argv[1])))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
