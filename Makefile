# Set-up contract: `make demo` and `make test` work on a fresh clone.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.vgp-installed
export MUJOCO_GL ?= egl

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

# The main job: plan, execute in MuJoCo, watch with the top camera, replan after the scheduled
# mix; the video shows both cameras and what vision read. Learned values persist in the plan
# base under the user's data directory (VGP_DATA_DIR to move it).
DEMO_VIDEO ?= build/demo.mp4

demo: $(STAMP)
	mkdir -p $(dir $(DEMO_VIDEO))
	$(BIN)/vgp run problems/mixed_pieces/demo_run.yaml --video $(DEMO_VIDEO)

lint: $(STAMP)
	$(BIN)/ruff check vgp tests bench
	$(BIN)/mypy

# one test process per core (pytest-xdist): the suite is CPU-bound and its tests independent
test: $(STAMP) lint
	$(BIN)/python -m pytest -q -n auto

bench: $(STAMP)
	$(BIN)/python bench/planners.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
