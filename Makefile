# Two entry points on a fresh machine: `make demo` and `make test`.
# Both create the virtual environment and install the project (with its test extra) first.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
DEMO_DIR ?= demo_out

.PHONY: install demo test lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# Bytecode for the project's own modules: where PYTHONDONTWRITEBYTECODE is set, every command
# would otherwise compile them again (about 25 ms of each `smcid identify`).
SOURCES := cli.py $(wildcard sigcomp/*.py identify/*.py smc_design/*.py)
$(VENV)/.compiled: $(VENV)/.installed $(SOURCES)
	$(BIN)/python -m compileall -q cli.py sigcomp identify smc_design
	touch $@

install: $(VENV)/.compiled

demo: install
	$(BIN)/smcid demo -o $(DEMO_DIR)

test: install
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: install
	$(BIN)/python bench/bench_sigcomp.py
	$(BIN)/python bench/bench_identify.py
	$(BIN)/python bench/bench_sim.py
	$(BIN)/python bench/bench_export_c.py

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache
