# cranelib: two commands on a fresh machine.
#   make book   -> create/reuse .venv, install, execute every chapter (papermill) and build _build/html
#   make test   -> same environment, run the whole test suite
# Options: make book PROFILE=quick | make book PARAMS=my.yaml
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.cranelib-installed
# numba's cache of the compiled solver, warmed by the install and again after an upgrade of the kernels' sources
WARM   := $(VENV)/.cranelib-compiled
KERNEL_SOURCES := $(wildcard cranelib/physics/*.py cranelib/kl/covariance.py cranelib/_jit.py)
PROFILE ?= paper
PARAMS ?=

.PHONY: all book test bench venv clean

all: book

$(STAMP): environment/requirements.txt pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment/requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

$(WARM): $(STAMP) $(KERNEL_SOURCES)
	@echo "compiling the solver into numba's cache (once per install, and after an upgrade of its sources)"
	$(PY) -c "import cranelib; cranelib.warmup()"
	@touch $(WARM)

venv: $(WARM)

book: $(WARM)
	@environment/system-deps.sh book
	$(PY) book/build.py --profile $(PROFILE) $(if $(PARAMS),--params $(PARAMS),)

# The suite runs on a fresh numba cache, so that no test can pass on stale compiled code; the kernels it uses are
# compiled into it once up front (not in each test process that first needs them, two chapters at a time).
test: $(STAMP)
	@environment/system-deps.sh test
	@cache=$$(mktemp -d) && trap 'rm -rf "$$cache"' EXIT && \
	  echo "numba cache for this run: $$cache (fresh)" && export NUMBA_CACHE_DIR="$$cache" && \
	  $(PY) -c "import cranelib; cranelib.warmup(kernels=('simulate', 'lanes', 'reference'))" && $(PY) -m pytest -q

bench: $(STAMP)
	$(PY) -m pip install --quiet -r environment/requirements-bench.txt
	$(PY) -m pip install --quiet --no-deps -r environment/requirements-bench-nodeps.txt
	$(PY) benchmarks/bench_simulation.py
	$(PY) benchmarks/bench_training.py
	$(PY) benchmarks/bench_surrogates.py
	$(PY) benchmarks/bench_uq.py
	$(PY) benchmarks/bench_sweep.py
	$(PY) benchmarks/bench_reliability.py
	$(PY) benchmarks/bench_book.py
	$(PY) benchmarks/readme_table.py

clean:
	rm -rf _build
