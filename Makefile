# The two commands a newcomer runs on a bare clone: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PIP    := $(BIN)/python -m pip

.PHONY: demo test test-slow fuzz bench lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# `make demo`: core install only (no torch), then the end-to-end demo on built-in synthetic data.
demo: $(BIN)/python
	$(PIP) install --quiet -e ".[plot]"
	$(BIN)/hapticlearn demo --out demo_out --seed 0 --overwrite

# `make test`: every extra, then the whole suite on both cores, one test file per worker (real-data tests run
# where ../shared/datasets exists; tests marked `slow` are left out).
test: $(BIN)/python
	$(PIP) install --quiet -e ".[all,test]"
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -p no:cacheprovider -n 2 --dist loadfile -m "not slow"

# `make test-slow`: the longer end-to-end runs left out of `make test`.
test-slow: $(BIN)/python
	$(PIP) install --quiet -e ".[all,test]"
	$(BIN)/python -m pytest -q -p no:cacheprovider -n 2 --dist loadfile -m "slow"

# `make fuzz`: the fuzzing harness's long profile (>= 10,000 generated bad inputs per area); prints its counts.
fuzz: $(BIN)/python
	$(PIP) install --quiet -e ".[all,test]"
	HAPTICLEARN_FUZZ_PROFILE=long $(BIN)/python -m pytest -q -p no:cacheprovider -m fuzz -s

bench: $(BIN)/python
	$(PIP) install --quiet -e ".[all,test]"
	$(BIN)/python benchmarks/run_all.py

lint: $(BIN)/python
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) demo_out bench_out .pytest_cache
