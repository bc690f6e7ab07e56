# Every target works from a fresh clone with nothing installed but Python 3.11: it makes .venv,
# installs through constraints.txt (the exact versions the tests and committed scores were made
# with), then runs. torch goes first so that pip takes the local CPU build, not a CUDA one.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip install --disable-pip-version-check --quiet -c constraints.txt
BENCH_OUT ?= bench_out
BENCH_SUITE ?= quick
BENCH_WORKERS ?= 2
DOCS_OUT ?= docs/_build/html
# The packages mypy checks (make test and make lint): the benchmark, its games, agents and boards.
TYPED := practice_bench agents games leaderboards
# Every warning an error, every cross-reference resolved, a fresh environment so that no warning
# hides in a page left unbuilt.
SPHINX := $(BIN)/sphinx-build -W --keep-going -n -E -q -b html docs $(DOCS_OUT)

# No display is needed: pygame draws to memory in tests and in the bench.
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy

.PHONY: bench docs notebooks test test-integration test-slow test-examples lint format install install-dev clean

# The quick suite (CPU, two runs at a time; what it takes on 2 cores is README.md's headline,
# made from its measured runs); rerunning resumes. The report and figures are made even when some
# runs failed, and then make fails with the run's exit code.
bench: $(VENV)/.installed-bench
	$(BIN)/practice-bench run --suite $(BENCH_SUITE) --workers $(BENCH_WORKERS) \
		--out $(BENCH_OUT)/$(BENCH_SUITE); status=$$?; \
	$(BIN)/practice-bench report $(BENCH_OUT)/$(BENCH_SUITE) \
		--plots $(BENCH_OUT)/$(BENCH_SUITE)/plots > $(BENCH_OUT)/$(BENCH_SUITE)/report.md \
		&& cat $(BENCH_OUT)/$(BENCH_SUITE)/report.md; exit $$((status || $$?))

# The fast layers: every unit and in-process test, lint and the docs; `make test-integration`
# runs the end-to-end ones (fresh processes, sandboxes, kernels, installs), and CI runs both.
test: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy $(TYPED)
	$(BIN)/python -m pytest -m "not slow and not integration" -n 2 --durations=20
	$(SPHINX)

test-integration: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -m "integration and not slow" -n 2 --durations=20

# The documentation site (docs/): MyST pages, autodoc, the CLI and results tables generated.
docs: $(VENV)/.installed-docs
	$(SPHINX)

# The learning tests that take minutes each (and the end-to-end ones, so that one target runs
# everything make test leaves out, but the examples' libraries).
test-slow: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -m "(slow or integration) and not examples" --durations=20

# examples/ with the libraries they train with (the [examples] extra: SB3, SuperSuit, RLlib's
# dependencies, TorchRL, BenchMARL; some 200 MB over install-dev), a few thousand steps each,
# minutes on 2 cores. Not part of `make test`, which installs none of them (they skip without).
test-examples: $(VENV)/.installed-examples
	$(BIN)/python -m pytest -m examples

# JupyterLab on the notebooks (analysis.ipynb reads PRACTICE_BENCH_RESULTS, default bench_out/quick).
notebooks: $(VENV)/.installed-notebooks
	$(BIN)/jupyter lab notebooks/

lint: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy $(TYPED)

format: $(VENV)/.installed-dev
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# .venv with practice-bench (and the [compare] extra; install-dev: [dev] too). Its command lands
# in .venv/bin/, not on PATH: `source .venv/bin/activate` puts it there.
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

$(VENV)/.installed-docs: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) torch==2.13.0
	$(PIP) -e ".[compare,docs]"
	touch $@

$(VENV)/.installed-notebooks: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) torch==2.13.0
	$(PIP) -e ".[compare,notebooks]"
	touch $@

$(VENV)/.installed-examples: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) torch==2.13.0
	$(PIP) -e ".[dev,compare,examples]"
	touch $@

clean:
	rm -rf $(VENV) $(BENCH_OUT) build *.egg-info docs/_build docs/_generated
