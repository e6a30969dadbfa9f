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

# The main job, headless in PyBullet: a synthetic human demonstration of pushing a heavy basket,
# learned into a primitive (stages 1-2 with the contact adjustment verified in simulation), then
# that primitive and the pair's nominal motion each run on seeded placements, judged by physics.
DEMO_OUT := out/demo
demo: $(STAMP)
	$(VENV)/bin/binomap doctor
	$(VENV)/bin/binomap demo synth pushing --object heavy_basket --seed 0 --out $(DEMO_OUT)/push-demo --force
	$(VENV)/bin/binomap learn $(DEMO_OUT)/push-demo --out $(DEMO_OUT)/pushing.json --force
	$(VENV)/bin/binomap show $(DEMO_OUT)/pushing.json --out $(DEMO_OUT)/pushing.png --force
	$(VENV)/bin/binomap bench --skill pushing --object heavy_basket --primitive $(DEMO_OUT)/pushing.json \
		--trials 3 --seed 0 --out $(DEMO_OUT)/bench-learned.json --force
	$(VENV)/bin/binomap nominal --skill pushing --object heavy_basket --trials 3 --seed 0 \
		--out $(DEMO_OUT)/nominal.json --force
	@echo "results in $(DEMO_OUT)/ (demo folder, primitive + report + plots, bench and nominal JSON)"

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
