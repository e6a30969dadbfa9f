# Set-up and entry points. `make demo` and `make test` work on a fresh machine with Python 3.11.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
# torch's CPU build lies on these machines' disk; a bare `torch` would download a CUDA build.
TORCH := torch==2.13.0

.PHONY: demo test lint typecheck system-deps bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

system-deps:
	@if $(PYTHON) -c "import ctypes.util,sys; sys.exit(0 if ctypes.util.find_library('usb-1.0') else 1)"; then :; \
	elif [ "$$(id -u)" = "0" ]; then \
		echo "installing libusb-1.0-0 (open3d needs it)"; \
		(apt-get update -qq && apt-get install -y -qq libusb-1.0-0) >/dev/null; \
	else \
		echo "open3d needs libusb-1.0: run 'sudo apt-get install -y libusb-1.0-0' and retry"; exit 1; \
	fi

# Versions come from constraints.txt, the numeric stack the README's figures were measured with.
$(STAMP): pyproject.toml constraints.txt | $(PY) system-deps
	$(PIP) install --quiet -c constraints.txt -e .
	@touch $@

$(TEST_STAMP): pyproject.toml constraints.txt | $(PY) system-deps
	$(PIP) install --quiet -c constraints.txt $(TORCH)
	$(PIP) install --quiet -c constraints.txt -e '.[test,dev,vlm]'
	@touch $@ $(STAMP)

# The main job, headless in PyBullet: the paper's rearrangement application as a YAML task. Three
# inverted bowls of different sizes are flipped upright by the learned pivoting primitive (learned
# first from a synthetic demonstration if out/primitives/ has none, which takes minutes), then
# grasped by friction at their rims and stacked, largest at the bottom, every step judged by
# physics. It writes the JSONL record and an MP4 of the run.
DEMO_OUT := out/demo
demo: $(STAMP)
	$(VENV)/bin/binomap doctor
	$(VENV)/bin/binomap run examples/tasks/rearrangement.yaml --record $(DEMO_OUT)/rearrangement.jsonl \
		--video $(DEMO_OUT)/rearrangement.mp4 --force
	@echo "results in $(DEMO_OUT)/ (rearrangement.jsonl: the record; rearrangement.mp4: the video)"

test: $(TEST_STAMP)
	$(VENV)/bin/python -m pytest -n 2 --maxschedchunk 1 -q --durations=15

# ruff, then the layers contract (pyproject's [tool.importlinter]): an import that runs back up fails.
lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports

typecheck: $(TEST_STAMP)
	$(VENV)/bin/mypy

clean:
	rm -rf $(VENV) build *.egg-info
