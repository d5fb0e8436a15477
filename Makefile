# hybridgen: `make demo` sets everything up and runs the paper's maze; `make test` runs the tests.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
HG := $(VENV)/bin/hybridgen
MODELS := $(wildcard examples/models/*.yaml)
export HYBRIDGEN_CACHE ?= $(CURDIR)/.cache/hybridgen

.PHONY: demo test venv compile figures clean help

help:
	@echo "make demo     create .venv, install, compile the example models, run the paper's maze"
	@echo "make test     run the test suite"
	@echo "make figures  refresh the README figures under docs/ from a demo run"

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	@command -v cc >/dev/null 2>&1 || (apt-get update -qq && apt-get install -y -qq gcc)
	touch $@

venv: $(VENV)/.installed

compile: venv
	@for m in $(MODELS); do $(HG) compile $$m || exit $$?; done

demo: compile
	$(HG) run examples/scenarios/paper_tracked.yaml --out runs/paper_tracked
	$(HG) run examples/scenarios/paper_wheeled.yaml --out runs/paper_wheeled
	@echo "figures: runs/paper_tracked/maze.png runs/paper_wheeled/maze.png (and controls.png)"

figures: demo
	mkdir -p docs
	cp runs/paper_tracked/maze.png docs/paper_tracked_maze.png
	cp runs/paper_tracked/controls.png docs/paper_tracked_controls.png
	cp runs/paper_wheeled/maze.png docs/paper_wheeled_maze.png
	cp runs/paper_wheeled/controls.png docs/paper_wheeled_controls.png

test: venv
	$(PY) -m pytest -q tests

clean:
	rm -rf runs .cache build *.egg-info
