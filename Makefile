# One entry point for everything: `make demo` runs the paper's walk, `make test` the suite.
# Both create the virtual environment on first use, so a fresh machine needs nothing else.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: help venv demo test lint bench clean browser

help:
	@echo "make demo   - set up, then run the paper's simulations (figures + timing table in $(OUT)/)"
	@echo "make test   - set up, then lint (ruff, mypy) and run the whole test suite"
	@echo "make lint   - ruff and mypy only"
	@echo "make bench  - benchmarks (writes benchmarks/results/)"

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,plot,proxsuite,fast]'
	touch $@

venv: $(BIN)/.installed

demo: venv
	$(BIN)/vhwalkgen demo --out $(OUT)

test: venv lint browser
	$(BIN)/python -m pytest -q

browser:  # headless Chromium for tests/test_browser.py: Debian's package, installed as root when missing
	@command -v chromium >/dev/null 2>&1 || { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; else echo "no chromium and not root: the browser tests will be skipped"; fi; }

lint: venv
	$(BIN)/ruff check src tests examples
	$(BIN)/mypy

bench: venv
	$(BIN)/vhwalkgen bench --out benchmarks/results

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info src/*.egg-info .pytest_cache
