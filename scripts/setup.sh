#!/usr/bin/env bash
# Idempotent setup of a fresh Debian 12/13 machine: apt packages, then .venv with pip packages.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PKGS="qgis python3-qgis qgis-providers xvfb python3-venv python3-scipy python3-gdal python3-dev build-essential libgeos-dev qttools5-dev-tools python3-pip"
missing=""
for p in $APT_PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup: installing apt packages:$missing"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv from /usr/bin/python3 (with system site packages, for qgis)"
  /usr/bin/python3 -m venv --system-site-packages .venv
fi

# GDAL's Python bindings are built against the system numpy: pin it so pip never replaces it.
mkdir -p .venv/semreg
/usr/bin/python3 -c 'import numpy; print(f"numpy=={numpy.__version__}")' > .venv/semreg/constraints.txt
want=$(cat requirements.txt requirements-dev.txt .venv/semreg/constraints.txt | sha256sum | cut -c1-16)
if [ "$(cat .venv/semreg/installed 2>/dev/null)" != "$want" ]; then
  echo "setup: installing pip packages into .venv"
  .venv/bin/python -m pip install -q --disable-pip-version-check \
    -r requirements.txt -r requirements-dev.txt -c .venv/semreg/constraints.txt
  echo "$want" > .venv/semreg/installed
fi

# One folder serves as QGIS_PLUGINPATH for qgis_process and, through a .pth file, makes the
# plugin importable as `semantic_registration` in the venv (tests, bench, scripts).
mkdir -p .semreg/plugins
ln -sfn "$(pwd)" .semreg/plugins/semantic_registration
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$(pwd)/.semreg/plugins" > "$site/semantic_registration.pth"
