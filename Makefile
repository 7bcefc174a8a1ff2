# ftgc: the two commands of the README are `make run` (main job) and `make test`; everything else hangs off them.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed

.PHONY: setup run test test-all test-wheel lint build check-generated check bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

# Main job: the damaged-B747 approach (seed Fig. 4.26-4.30): plots and metrics in out/b747-approach/.
run: setup
	$(BIN)/ftgc-gen build
	$(BIN)/ftgc-gen sim b747-approach --out out/b747-approach

# the suite on every core (pytest-xdist; a file's tests stay together, so module fixtures are built once)
PYTEST_JOBS ?= -n auto --dist loadfile

test: setup
	$(BIN)/ruff check ftgc_codegen tests
	$(BIN)/ftgc-gen build --check
	$(BIN)/pytest -q $(PYTEST_JOBS)

test-all: setup
	$(BIN)/pytest -q $(PYTEST_JOBS) -m "slow or not slow"

# Installable (issue 15 item 8): build the wheel, install it into a fresh venv, run the tutorial outside the checkout.
test-wheel: setup
	$(BIN)/pytest -q -m slow tests/core/test_wheel.py

lint: setup
	$(BIN)/ruff check ftgc_codegen tests

build: setup
	$(BIN)/ftgc-gen build

check-generated: setup
	$(BIN)/ftgc-gen build --check

check: setup
	$(BIN)/ftgc-gen check

bench: setup
	$(BIN)/ftgc-gen bench --out out/bench --readme README.md

clean:
	rm -rf build out

# ---- reliability (issue 7): fuzzing, sanitizers, -Werror; driver in ftgc_codegen/fuzz.py, harnesses in tests/c/
.PHONY: fuzz sanitize werror

# On demand: 1 000 000 Riccati cases and 1 000 000 steps of every generated controller (counts are printed).
fuzz: setup
	$(BIN)/python -m ftgc_codegen.fuzz all --cases 1000000 --steps 1000000

# CI: all generated C and the harnesses with -Werror, then every generated controller and the Riccati
# harness built with -fsanitize=address,undefined -fno-omit-frame-pointer -g and run; must be clean.
sanitize: setup werror
	$(BIN)/python -m ftgc_codegen.fuzz sanitize

werror: setup
	$(BIN)/python -m ftgc_codegen.fuzz werror
