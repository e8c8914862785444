# Two commands do all set-up on a fresh machine (see README.md):
#   make reproduce   # install into .venv, then run the paper's case study (figures in results/)
#   make test        # install into .venv, then run the whole test suite
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= results
# Small dense factorisations are slower with threaded BLAS on 2 shared cores (and
# reproduce already runs one process per core): one BLAS thread a process.
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: install reproduce test test-fast test-machines lint docs wheel-check bench readme-numbers readme-numbers-check clean

$(BIN)/fracpin: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[dev,mujoco,franka,docs]'
	touch $(BIN)/fracpin

install: $(BIN)/fracpin

reproduce: install
	$(BIN)/fracpin reproduce --out $(OUT)

test: install
	$(BIN)/python -m pytest --durations=25

test-fast: install
	$(BIN)/python -m pytest -m "not slow"

# The suite as another machine would run it (docs/results/validation.md, "The same answers on every machine"):
# with 2 BLAS threads, then with the inputs of path-dependent computations perturbed at
# 1e-14 relative (pytest --perturb, read by fracpin.regressors.reproducibility). A test that depends
# on rounding fails here as it would elsewhere. TESTS='-m "not slow"': the fast tests only.
TESTS ?=
PERTURB ?= 1e-14,1
test-machines: install
	OPENBLAS_NUM_THREADS=2 $(BIN)/python -m pytest $(TESTS)
	$(BIN)/python -m pytest --perturb=$(PERTURB) $(TESTS)

lint: install
	$(BIN)/ruff check src tests examples benchmarks tools
	$(BIN)/ruff format --check src tests examples benchmarks tools
	$(BIN)/mypy

# The documentation site (mkdocs.yml, docs/) into site/; --strict: a broken link, a page
# missing from the nav or an API name mkdocstrings cannot find fails the build
docs: install
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

# python -m build (sdist and wheel, no deprecation warning), the wheel installed into a fresh
# venv outside the repository, its `fracpin robots` and a short `fracpin simulate`
wheel-check: install
	tools/check_wheel.sh $(BIN)/python

# The <!-- numbers: <command> --> blocks of README.md and docs/: rewrite them, or check them (exit 1 + diff)
readme-numbers: install
	$(BIN)/python tools/readme_numbers.py

readme-numbers-check: install
	$(BIN)/python tools/readme_numbers.py --check

bench: install
	for script in benchmarks/bench_*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf $(VENV) $(OUT) build dist site *.egg-info src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
