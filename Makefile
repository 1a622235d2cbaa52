# Set-up and main entry points. Each target creates .venv and installs porofilm first.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test validation bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# The CPU build of torch first, so that botorch does not pull a CUDA build.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/porofilm demo --out demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

validation: $(STAMP)
	$(BIN)/python -m pytest -q -m validation

bench: $(STAMP)
	# the peers (bayes_opt) and the previous nutrient solver (pyamg) that the benchmarks compare against
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	for script in benchmarks/bench_*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf $(VENV) demo
