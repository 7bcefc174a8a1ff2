# ftgc: the two commands of the README are `make run` (main job) and `make test`; everything else hangs off them.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed

.PHONY: setup run test test-all lint build check-generated check bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

# Main job: until the damaged-B747 approach scenario lands, the reference servo scenario (z bias + integral servo).
run: setup
	$(BIN)/ftgc-gen build
	$(BIN)/ftgc-gen sim ref-servo-step --out out/ref-servo-step

test: setup
	$(BIN)/ruff check ftgc_codegen models tests
	$(BIN)/ftgc-gen build --check
	$(BIN)/pytest -q

test-all: setup
	$(BIN)/pytest -q -m "slow or not slow"

lint: setup
	$(BIN)/ruff check ftgc_codegen models tests

build: setup
	$(BIN)/ftgc-gen build

check-generated: setup
	$(BIN)/ftgc-gen build --check

check: setup
	$(BIN)/ftgc-gen check

bench: setup
	$(BIN)/ftgc-gen bench --out out/bench

clean:
	rm -rf build out
