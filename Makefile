PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# numba's cache follows a function's own file only: a kernel of _rrt_kernels.py keeps
# the machine code of the _kernels.py functions it calls (the roll-out among them)
# after an edit to _kernels.py alone. One cache per version of the two files makes an
# edit to either recompile both.
KERNELS := src/apfplan/_kernels.py src/apfplan/_rrt_kernels.py
KERNELS_HASH := $(shell $(PYTHON) -c "import hashlib, sys; print(hashlib.sha256(b''.join(open(f, 'rb').read() for f in sys.argv[1:])).hexdigest()[:16])" $(KERNELS))
export NUMBA_CACHE_DIR := $(CURDIR)/$(VENV)/numba-cache/$(KERNELS_HASH)

.PHONY: demo test lint typecheck bench clean numba-cache

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# the current kernels' cache, and no older one
numba-cache: $(STAMP)
	@mkdir -p $(NUMBA_CACHE_DIR)
	@find $(VENV)/numba-cache -mindepth 1 -maxdepth 1 ! -name $(KERNELS_HASH) -exec rm -rf {} +

demo: $(STAMP) numba-cache
	$(BIN)/apfplan compare paper --out out/paper

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy src/apfplan

test: lint typecheck numba-cache
	$(BIN)/python -m pytest

bench: $(STAMP) numba-cache
	$(BIN)/python benchmarks/plan_speed.py

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .hypothesis
