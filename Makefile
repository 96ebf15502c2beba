# The two commands of the README: `make demo` and `make test`. Both set up .venv themselves, with
# dmapf, every extra (render, experiments, cluster, service) and the developer tools.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint typecheck layers bench reproduce reproduce-paper reproduce-changes clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "make: $(PYTHON) not found (set PYTHON=...)"; exit 2; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,all,service-test]'
	touch $(STAMP)

install: $(STAMP)

demo: install
	$(BIN)/dmapf demo

# The scripts under docs/ import dmapf: linted and type-checked with it so that they keep up with it
# (mypy's list of files, pyproject.toml's [tool.mypy], names them too).
SCRIPTS := docs/reproduction docs/benchmarks

lint: install
	$(BIN)/ruff check src tests $(SCRIPTS)
	$(BIN)/ruff format --check src tests $(SCRIPTS)

typecheck: install
	$(BIN)/mypy

# The layers of pyproject.toml's [tool.importlinter]: no module imports one of a higher layer.
layers: install
	$(BIN)/lint-imports

test: install lint typecheck layers
	$(BIN)/pytest

bench: install
	$(BIN)/dmapf bench mapf

# The paper reproduced: both experiments in full with the fast encoding, then docs/reproduction.md
# written from the results (docs/reproduction/reproduce.py). Resumable: a rerun makes only the
# runs missing from $(REPRO). `reproduce-paper` adds the paper encoding's sample (one instance per
# setup and per map) and its columns. REPRO_OPTIONS go to every `dmapf experiment` (e.g. --workers 2).
REPRO ?= results/reproduce
REPRO_OPTIONS ?=
REPRODUCE := $(BIN)/python docs/reproduction/reproduce.py

reproduce: install
	$(REPRODUCE) run $(REPRO)/exp1-fast exp1 --encoding fast $(REPRO_OPTIONS)
	$(REPRODUCE) run $(REPRO)/exp2-fast exp2 --encoding fast $(REPRO_OPTIONS)
	$(REPRODUCE) page $(REPRO)

reproduce-paper: install
	$(REPRODUCE) run $(REPRO)/exp1-paper exp1 --encoding paper --limit 1 $(REPRO_OPTIONS)
	$(REPRODUCE) run $(REPRO)/exp2-paper exp2 --encoding paper --limit 1 $(REPRO_OPTIONS)
	$(REPRODUCE) page $(REPRO)

# Issue 13's measurement: the same experiments again with --changes min (methods Replan+min, ...),
# into the same folders, so that the page sets them beside the paper's methods of the same run.
reproduce-changes: install
	$(REPRODUCE) run $(REPRO)/exp1-fast exp1 --encoding fast --changes min $(REPRO_OPTIONS)
	$(REPRODUCE) run $(REPRO)/exp2-fast exp2 --encoding fast --changes min $(REPRO_OPTIONS)
	$(REPRODUCE) page $(REPRO)

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
