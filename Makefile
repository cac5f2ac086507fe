# ddarm — the quick start is `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/demo
GALLERY := out/reproduce/gallery.md
# pytest's worker processes (pytest-xdist): most tests run one process at a time (a ddarm
# command, a run), so two workers keep both of a two-core machine's cores busy; `make test
# TEST_WORKERS=auto` takes every core, `TEST_WORKERS=0` runs in this process alone.
TEST_WORKERS ?= 2

.PHONY: demo test test-prerequisites lint docs gallery bench convergence clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ddarm run scenarios/full_task.toml --out $(OUT) --rrd $(OUT)/recording.rrd
	@echo ""
	@echo "Recording: $(OUT)/recording.rrd"
	@echo "Figures:   $(OUT)/plots/ (force.png, position.png, velocity.png)"
	@echo "Summary:   $(OUT)/summary.json (arrays in $(OUT)/run.npz)"
	@echo "Open the recording with:  $(BIN)/ddarm view $(OUT)/recording.rrd"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs/hooks.py
	$(BIN)/ruff format --check src tests benchmarks docs/hooks.py
	$(BIN)/mypy

test: test-prerequisites $(STAMP) lint docs
	$(BIN)/pytest -q -n $(TEST_WORKERS)

# The documentation site (mkdocs-material) into build/site; --strict: a broken link fails it.
docs: $(STAMP) $(GALLERY)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	@echo "Site: build/site/index.html (serve it with: $(BIN)/mkdocs serve)"

# The gallery page is what `ddarm reproduce all` writes (about a minute on 2 cores); it is run
# again when the code, models, scenarios or controllers change. A failing claim still writes
# the gallery (and shows there as FAIL), so its exit code does not stop the site.
$(GALLERY): $(STAMP) $(shell find src models scenarios controllers -type f \( -name '*.py' -o -name '*.xml' -o -name '*.toml' \))
	-$(BIN)/ddarm reproduce all --out out/reproduce

gallery:
	rm -f $(GALLERY)
	$(MAKE) docs

# What the tests need beyond the virtualenv (Chromium for the viewer's browser test).
test-prerequisites:
	@.ci/test-prerequisites

bench: $(STAMP)
	cd benchmarks && ../$(BIN)/python bench_startup.py && ../$(BIN)/python bench_loop.py && ../$(BIN)/python bench_floor.py && ../$(BIN)/python bench_potentials.py && ../$(BIN)/python bench_recording.py && ../$(BIN)/python bench_contact.py && ../$(BIN)/python bench_assembly.py && ../$(BIN)/python bench_sweep.py && ../$(BIN)/python bench_gym.py

convergence: $(STAMP)
	$(BIN)/python -m ddarm.studies.convergence

clean:
	rm -rf $(VENV) out build dist src/ddarm.egg-info .pytest_cache .mypy_cache .ruff_cache
