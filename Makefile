# One entry point for everything: `make demo` runs the paper's walk, `make test` the suite.
# Both create the virtual environment on first use, so a fresh machine needs nothing else.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= out
# Test processes: one per core (pytest-xdist); each test module stays on one worker, so its
# module-scoped runs are made once. TEST_WORKERS=0 runs the suite in this process.
TEST_WORKERS ?= auto

.PHONY: help venv demo test lint docs dist-check bench clean browser

help:
	@echo "make demo       - set up, then run the paper's simulations (figures + timing table in $(OUT)/)"
	@echo "make test       - set up, then lint (ruff, mypy) and run the whole test suite"
	@echo "make lint       - ruff and mypy only"
	@echo "make docs       - the documentation site with the API reference (mkdocs --strict, in site/)"
	@echo "make dist-check - build the wheel and sdist, install the wheel in a fresh venv, smoke-test it"
	@echo "make bench      - benchmarks (writes benchmarks/results/)"

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# One stamp per set of extras, all in the one venv: each target installs what it needs and no more
# (`make demo` the core dependencies alone, `make test` the test tools, `make docs` mkdocs).
$(BIN)/.installed-core: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(BIN)/.installed-%: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[$*]'
	touch $@

venv: $(BIN)/.installed-test

demo: $(BIN)/.installed-core
	$(BIN)/vhwalkgen demo --out $(OUT)

test: lint browser
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadscope --durations=15

browser:  # headless Chromium for tests/test_browser.py: Debian's package, installed as root when missing
	@command -v chromium >/dev/null 2>&1 || { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; else echo "no chromium and not root: the browser tests will be skipped"; fi; }

lint: $(BIN)/.installed-test
	$(BIN)/ruff check src tests examples .ci
	$(BIN)/mypy

docs: $(BIN)/.installed-docs
	$(BIN)/mkdocs build --strict --site-dir site

dist-check: $(BIN)/.installed-dist
	$(BIN)/python .ci/dist_check.py --python $(PYTHON)

bench: $(BIN)/.installed-test
	$(BIN)/python benchmarks/bench.py --out benchmarks/results

clean:
	rm -rf $(VENV) $(OUT) build dist site *.egg-info src/*.egg-info .pytest_cache
