# Every target works from a fresh clone with nothing installed but Python 3.11: it makes .venv,
# installs through constraints.txt (the exact versions the tests and committed scores were made
# with), then runs. torch goes first so that pip takes the local CPU build, not a CUDA one.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip install --disable-pip-version-check --quiet -c constraints.txt
BENCH_OUT ?= bench_out

# No display is needed: pygame draws to memory in tests and in the bench.
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy

.PHONY: bench test test-slow lint format install install-dev clean

bench: $(VENV)/.installed-bench
	$(BIN)/practice-bench demo --out $(BENCH_OUT)/demo
	$(BIN)/practice-bench perf

test: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -m "not slow"

test-slow: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -m slow

lint: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(VENV)/.installed-dev
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

install: $(VENV)/.installed-bench
install-dev: $(VENV)/.installed-dev

$(BIN)/python:
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "practice-bench needs Python >= 3.11"'
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed-bench: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) torch==2.13.0
	$(PIP) -e ".[compare]"
	touch $@

$(VENV)/.installed-dev: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) torch==2.13.0
	$(PIP) -e ".[dev,compare]"
	touch $@

clean:
	rm -rf $(VENV) $(BENCH_OUT) build *.egg-info
