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
	$(BIN)/python -m pip install -q -e '.[dev,ray]'
	touch $(STAMP)

# The main job: plan, execute in MuJoCo, watch with the top camera, replan after the scheduled
# mix; the video shows both cameras and what vision read. The demo learns in its own plan base
# in build/, started fresh every time, so that every `make demo` behaves the same (the user's
# own base under the data directory is not touched).
DEMO_DIR ?= build
DEMO_VIDEO ?= $(DEMO_DIR)/demo.mp4
DEMO_DB ?= $(DEMO_DIR)/demo-plans.sqlite
DEMO_REPORT ?= $(DEMO_DIR)/demo-report

demo: $(STAMP)
	mkdir -p $(DEMO_DIR) $(dir $(DEMO_VIDEO))
	rm -f $(DEMO_DB) $(DEMO_DB)-wal $(DEMO_DB)-shm
	$(BIN)/vgp run problems/mixed_pieces/demo_run.yaml --video $(DEMO_VIDEO) --db $(DEMO_DB) \
	    --report $(DEMO_REPORT)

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
