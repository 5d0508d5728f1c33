# Two entry points on a fresh machine: `make demo` and `make test`.
# Both create the virtual environment and install the project (with its test extra) first;
# `make test` also installs the browser the report test renders in, when it is missing.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
DEMO_DIR ?= demo_out

.PHONY: install demo test test-fast test-scale browser docs lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# Bytecode for the project's own modules: where PYTHONDONTWRITEBYTECODE is set, every command
# would otherwise compile them again.
PACKAGES := __init__.py cli.py _clikit.py _cli _common sigcomp identify smc_design
SOURCES := __init__.py cli.py _clikit.py $(shell find _cli _common sigcomp identify smc_design -name '*.py')
$(VENV)/.compiled: $(VENV)/.installed $(SOURCES)
	$(BIN)/python -m compileall -q $(PACKAGES)
	touch $@

install: $(VENV)/.compiled

# The report test renders report.html in Debian's headless chromium: installed when missing
# and we are root (as on a fresh CI machine), waiting out a held package lock; otherwise one
# line says what to install.
browser:
	@scripts/install_browser.sh

demo: install
	$(BIN)/smcid demo -o $(DEMO_DIR)

test: install browser
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder

# Everything but the slow tests and the browser tests.
test-fast: install
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder -m "not slow and not browser and not scale and not docs"

# The full-scale acceptance runs (the 100-robot, 60-day fleet; docs/fleet.md).
test-scale: install
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder -m scale

# The documentation site: Sphinx with warnings as errors (every gallery example runs while it
# builds), then the built pages are checked in headless chromium.
$(VENV)/.docs-installed: $(VENV)/.installed
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	touch $@

docs: $(VENV)/.docs-installed browser
	rm -rf docs/_build docs/api docs/auto_examples
	$(BIN)/python -m sphinx -b html -W --keep-going -q docs docs/_build/html
	$(BIN)/python -m pytest -q -m docs tests/docs

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: install
	$(BIN)/python bench/bench_sigcomp.py
	$(BIN)/python bench/bench_identify.py
	$(BIN)/python bench/bench_sim.py
	$(BIN)/python bench/bench_export_c.py
	$(BIN)/python bench/bench_protocol.py
	$(BIN)/python bench/bench_fleet.py

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache build docs/_build docs/api docs/auto_examples
