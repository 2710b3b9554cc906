PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# numba's cache follows a function's own file only: a kernel of rrt_kernels.py (or
# fieldmath.py) keeps the machine code of the kernels.py functions it calls (the roll-out
# among them) after an edit to kernels.py alone. One cache per version of the engine's
# files makes an edit to any recompile them all.
KERNELS := src/apfplan/_engine/kernels.py src/apfplan/_engine/rrt_kernels.py src/apfplan/_engine/fieldmath.py
KERNELS_HASH := $(shell $(PYTHON) -c "import hashlib, sys; print(hashlib.sha256(b''.join(open(f, 'rb').read() for f in sys.argv[1:])).hexdigest()[:16])" $(KERNELS))
export NUMBA_CACHE_DIR := $(CURDIR)/$(VENV)/numba-cache/$(KERNELS_HASH)

# uv installs the environment from uv.lock; uv itself comes, pinned by hash, from
# tools/uv.txt into its own venv. No Python is downloaded: uv uses $(PYTHON).
UV_DIR := .tools/uv
UV := $(UV_DIR)/bin/uv
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(VENV)
# and compiles the installed modules' bytecode, as pip does: without it, where .pyc files
# may not be written (PYTHONDONTWRITEBYTECODE), every process compiled numba, scipy,
# matplotlib, ... from source again (3-5 s of each `apfplan` call, docs/performance.md)
export UV_COMPILE_BYTECODE := 1

.PHONY: demo test lint typecheck bench clean numba-cache lock lock-check

$(UV): tools/uv.txt
	rm -rf $(UV_DIR)
	$(PYTHON) -m venv $(UV_DIR)
	$(UV_DIR)/bin/python -m pip install --quiet --require-hashes -r tools/uv.txt
	touch $(UV)

# exactly the locked versions (runtime, every extra, the dev group); --locked fails
# when uv.lock is out of date with pyproject.toml instead of re-resolving
$(STAMP): pyproject.toml uv.lock $(UV)
	$(UV) sync --locked --all-extras --python $(PYTHON)
	touch $(STAMP)

# refresh the lock to the newest releases that pyproject.toml allows
lock: $(UV)
	$(UV) lock --upgrade --python $(PYTHON)

# does uv.lock still match pyproject.toml?
lock-check: $(UV)
	$(UV) lock --check --python $(PYTHON)

# the current kernels' cache, and no older one
numba-cache: $(STAMP)
	@mkdir -p $(NUMBA_CACHE_DIR)
	@find $(VENV)/numba-cache -mindepth 1 -maxdepth 1 ! -name $(KERNELS_HASH) -exec rm -rf {} +

demo: $(STAMP) numba-cache
	$(BIN)/apfplan compare paper --out out/paper

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/lint-imports

typecheck: $(STAMP)
	$(BIN)/mypy src/apfplan

test: lint typecheck numba-cache
	$(BIN)/python -m pytest

bench: $(STAMP) numba-cache
	$(BIN)/python benchmarks/plan_speed.py

clean:
	rm -rf $(VENV) .tools out .pytest_cache .mypy_cache .hypothesis
