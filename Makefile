# make demo   set up the machine, generate the demo scene, run the pipeline headless
# make test   set up the machine, run the test suite
# make bench  set up the machine, run the benchmarks (minutes; prints figures)
# make package  the plugin ZIP for the QGIS plugin repository, checked (dist/)
# make ts       bring the translation sources i18n/*.ts up to date with the code
SHELL := /bin/bash
PY := .venv/bin/python
export QT_QPA_PLATFORM := offscreen

.PHONY: setup demo test bench package ts

setup:
	@bash scripts/setup.sh

demo: setup
	@bash scripts/demo.sh

test: setup
	@.venv/bin/pytest

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

package: setup
	@/usr/bin/python3 scripts/package.py

ts:
	@/usr/bin/python3 scripts/i18n.py
