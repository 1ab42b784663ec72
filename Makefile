# incflat: the artifact DAG. Cargo decides when Rust code is stale; make decides
# which artifacts are stale. Logic lives in Rust, not here.
#
#   make run                      # the default mesh through every stage -> out/<name>/
#   make run MESH=path/mesh.obj   # any mesh (OBJ, OFF, PLY, glTF/GLB)
#   make run MESH=m.off CONES=m.sings   # swap in external cones (json, _Th_hat, sings, rawfield)
#   make run ARAP_CONFIG=config/arap-global-unguarded.toml   # no fan weights, no step guard (cone fans may fold)
#   make grid MESH=path/mesh.obj [GRID_ARGS="--quads 4000"]   # integer-grid map -> out/<name>/grid.obj, grid.glb
#                                                              # (a non-default density: out/<name>/grid-quads-4000/)
#   make quads MESH=path/mesh.obj [GRID_ARGS=...]   # quad mesh -> out/<name>/quads.obj, quads.glb, quads.map.json
#   make python                   # the Python wheel -> target/wheels/incflat-*.whl (maturin)
#   make python-test              # the wheel in a fresh venv (numpy, pytest) and its tests
#   make workflow                 # the Snakemake workflow on workflow/config.yaml's meshes -> out/<name>/, out/stats.tsv
#   make test                     # the whole test suite (what CI runs): cargo tests + e2e + stress subset
#   make stress                   # generated stress families through make run, verified -> out/stress/stress.md
#   make e2e                      # end-to-end snapshot of make run on three fixtures
#   make digests / digests-check  # artifact SHA-256s before / after a refactor
#   make lint                     # rustfmt check and clippy -D warnings
#   make fixtures                 # regenerate fixtures/meshes from incflat-testkit
#   make report MESH=...          # pictures + HTML page (make run writes it too)
#   make inspect ART=out/x/mesh.art
.DELETE_ON_ERROR:
.SECONDARY:
.SUFFIXES:
MAKEFLAGS += --no-builtin-rules

CARGO   ?= cargo
PROFILE ?= release
BIN     := target/$(PROFILE)
MESH    ?= fixtures/meshes/genus2_blob.obj
NAME    := $(basename $(notdir $(MESH)))
OUT     ?= out
# CONES=path swaps external cones in for the rounding stage; such runs get their
# own folder, so artifacts of different cone sources never mix.
CONES   ?=
# ARAP_CONFIG=path replaces arap-global's config; a non-default one gets its own
# folder suffix too.
ARAP_CONFIG ?= config/arap-global.toml
# WELD=1 merges exactly duplicated vertex positions at import; the mesh then
# differs, so such runs get a -weld folder suffix.
WELD    ?=
WELD_FLAG := $(if $(strip $(WELD)),--weld,)
DIR     := $(OUT)/$(NAME)$(if $(strip $(CONES)),-$(notdir $(CONES)),)$(if $(strip $(WELD)),-weld,)$(if $(filter-out config/arap-global.toml,$(ARAP_CONFIG)),-$(basename $(notdir $(ARAP_CONFIG))),)

# GRID_ARGS: the grid density of `make grid`, --quads N or --edge H (mesh units);
# by default max(4000, 400 per cone) quads. A non-default density gets its own
# folder below $(DIR), since the cone collapse (a +1/-1 pair closer than two
# grid edges cancels) depends on it.
GRID_ARGS ?=
empty :=
space := $(empty) $(empty)
comma := ,
GRID_TAG := $(subst $(space),-,$(strip $(subst --,,$(GRID_ARGS))))
GDIR    := $(DIR)$(if $(GRID_TAG),/grid-$(GRID_TAG),)

# Python for the tools and the wheel. maturin and snakemake are used from PATH
# when there, else pip-installed into $(OUT)/tools-venv; python-test's fresh
# venv is $(OUT)/python-venv.
PYTHON ?= python3
PY_VENV := $(abspath $(OUT))/python-venv
TOOLS_VENV := $(abspath $(OUT))/tools-venv
SNAKEMAKE ?= $(or $(shell command -v snakemake 2>/dev/null),$(TOOLS_VENV)/bin/snakemake)
MATURIN ?= $(or $(shell command -v maturin 2>/dev/null),$(TOOLS_VENV)/bin/maturin)
SNAKEMAKE_DEP := $(filter $(TOOLS_VENV)/%,$(SNAKEMAKE))
MATURIN_DEP := $(filter $(TOOLS_VENV)/%,$(MATURIN))

STAGE_BINS := mesh-io discrete-geometry cone-flatten cone-round cross-field arap-global integer-grid quad-extract incflat-inspect incflat-report

.PHONY: run grid quads report build test lint fixtures inspect clean-out
run: $(DIR)/param.obj $(DIR)/param.glb $(DIR)/repair.json $(DIR)/report/index.html
	@echo "incflat: $(MESH) parametrized: $(DIR)/param.obj, $(DIR)/param.glb (artifacts in $(DIR)/)"
	@echo "incflat: report: $(DIR)/report/index.html"

report: $(DIR)/report/index.html
	@echo "incflat: report: $(DIR)/report/index.html"

# The integer-grid map: the cones collapsed for the density, their field and
# seamless map, then the integer rounding; the report then shows the grid map.
grid: $(GDIR)/grid.obj $(GDIR)/grid.glb
	@$(MAKE) --no-print-directory $(GDIR)/report/index.html
	@echo "incflat: $(MESH) integer-grid map: $(GDIR)/grid.obj, $(GDIR)/grid.glb (report $(GDIR)/report/index.html)"

# The quad mesh read off the integer-grid map (QEx): irregular vertices only at
# the cones; quads.map.json gives each quad vertex's input face and barycentric
# coordinates.
quads: $(GDIR)/quads.obj $(GDIR)/quads.glb $(GDIR)/quads.map.json
	@$(MAKE) --no-print-directory $(GDIR)/report/index.html
	@echo "incflat: $(MESH) quad mesh: $(GDIR)/quads.obj, $(GDIR)/quads.glb (sources of its vertices: $(GDIR)/quads.map.json; report $(GDIR)/report/index.html)"

# Runs every time; cargo relinks a binary only when its code changed, so a stage
# reruns exactly when its own binary (or an input) is newer than its output.
build:
	$(CARGO) build --profile $(PROFILE) --locked --workspace --bins --quiet

$(addprefix $(BIN)/,$(STAGE_BINS)): build ; @:

$(DIR)/mesh.art: $(MESH) $(BIN)/mesh-io
	@mkdir -p $(@D)
	$(BIN)/mesh-io import $(WELD_FLAG) $< --output $@

$(DIR)/geometry.art: $(DIR)/mesh.art $(BIN)/discrete-geometry
	$(BIN)/discrete-geometry --mesh $< --output $@

$(DIR)/candidates.art: $(DIR)/mesh.art $(DIR)/geometry.art config/cone-flatten.toml $(BIN)/cone-flatten
	$(BIN)/cone-flatten --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art --config config/cone-flatten.toml \
		--stats $(DIR)/candidates.stats.json --output $@

ifeq ($(strip $(CONES)),)
$(DIR)/cones.art: $(DIR)/mesh.art $(DIR)/geometry.art $(DIR)/candidates.art config/cone-round.toml $(BIN)/cone-round
	$(BIN)/cone-round round --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art \
		--candidates $(DIR)/candidates.art --config config/cone-round.toml --output $@
else
$(DIR)/cones.art: $(CONES) $(DIR)/mesh.art $(DIR)/geometry.art config/cone-round.toml $(BIN)/cone-round
	$(BIN)/cone-round import --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art \
		--cones $(CONES) --config config/cone-round.toml --output $@
endif

$(DIR)/field.art: $(DIR)/mesh.art $(DIR)/geometry.art $(DIR)/cones.art $(BIN)/cross-field
	$(BIN)/cross-field --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art --cones $(DIR)/cones.art --output $@

$(DIR)/param.art: $(DIR)/mesh.art $(DIR)/cones.art $(DIR)/field.art $(ARAP_CONFIG) $(BIN)/arap-global
	$(BIN)/arap-global --mesh $(DIR)/mesh.art --cones $(DIR)/cones.art --field $(DIR)/field.art \
		--config $(ARAP_CONFIG) --output $@

$(DIR)/param.obj: $(DIR)/mesh.art $(DIR)/param.art $(BIN)/mesh-io
	$(BIN)/mesh-io export --mesh $(DIR)/mesh.art --param $(DIR)/param.art --obj $@

$(DIR)/repair.json: $(DIR)/mesh.art $(BIN)/mesh-io
	$(BIN)/mesh-io repair-map --mesh $(DIR)/mesh.art --output $@

$(DIR)/param.glb: $(DIR)/mesh.art $(DIR)/param.art $(BIN)/mesh-io
	$(BIN)/mesh-io export --mesh $(DIR)/mesh.art --param $(DIR)/param.art --glb $@

$(GDIR)/grid-cones.art: $(DIR)/mesh.art $(DIR)/geometry.art $(DIR)/cones.art config/cone-round.toml $(BIN)/cone-round
	@mkdir -p $(@D)
	$(BIN)/cone-round collapse --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art --cones $(DIR)/cones.art \
		$(GRID_ARGS) --config config/cone-round.toml --output $@

$(GDIR)/grid-field.art: $(DIR)/mesh.art $(DIR)/geometry.art $(GDIR)/grid-cones.art $(BIN)/cross-field
	$(BIN)/cross-field --mesh $(DIR)/mesh.art --geometry $(DIR)/geometry.art --cones $(GDIR)/grid-cones.art --output $@

$(GDIR)/grid-param.art: $(DIR)/mesh.art $(GDIR)/grid-cones.art $(GDIR)/grid-field.art $(ARAP_CONFIG) $(BIN)/arap-global
	$(BIN)/arap-global --mesh $(DIR)/mesh.art --cones $(GDIR)/grid-cones.art --field $(GDIR)/grid-field.art \
		--config $(ARAP_CONFIG) --output $@

$(GDIR)/grid.art: $(DIR)/mesh.art $(GDIR)/grid-cones.art $(GDIR)/grid-field.art $(GDIR)/grid-param.art config/integer-grid.toml $(BIN)/integer-grid
	$(BIN)/integer-grid --mesh $(DIR)/mesh.art --cones $(GDIR)/grid-cones.art --field $(GDIR)/grid-field.art \
		--param $(GDIR)/grid-param.art $(GRID_ARGS) --config config/integer-grid.toml --output $@

$(GDIR)/grid.obj: $(DIR)/mesh.art $(GDIR)/grid.art $(BIN)/mesh-io
	$(BIN)/mesh-io export --mesh $(DIR)/mesh.art --grid $(GDIR)/grid.art --obj $@

$(GDIR)/grid.glb: $(DIR)/mesh.art $(GDIR)/grid.art $(BIN)/mesh-io
	$(BIN)/mesh-io export --mesh $(DIR)/mesh.art --grid $(GDIR)/grid.art --glb $@

$(GDIR)/quads.art: $(DIR)/mesh.art $(GDIR)/grid.art $(BIN)/quad-extract
	$(BIN)/quad-extract --mesh $(DIR)/mesh.art --grid $(GDIR)/grid.art --output $@

$(GDIR)/quads.obj: $(GDIR)/quads.art $(BIN)/mesh-io
	$(BIN)/mesh-io export-quads --quads $< --obj $@

$(GDIR)/quads.glb: $(GDIR)/quads.art $(BIN)/mesh-io
	$(BIN)/mesh-io export-quads --quads $< --glb $@

$(GDIR)/quads.map.json: $(GDIR)/quads.art $(BIN)/mesh-io
	$(BIN)/mesh-io export-quads --quads $< --map $@

# Pictures and the HTML page; the flattening history only when the cones come
# from flattening (not with CONES=); the integer-grid map when it exists (make
# grid writes it, then rebuilds the report).
REPORT_CAND := $(if $(strip $(CONES)),,$(DIR)/candidates.art)
REPORT_GRID := $(wildcard $(DIR)/grid.art)
REPORT_QUADS := $(wildcard $(DIR)/quads.art)
$(DIR)/report/index.html: $(DIR)/mesh.art $(DIR)/cones.art $(DIR)/param.art $(REPORT_CAND) $(REPORT_GRID) $(REPORT_QUADS) $(BIN)/incflat-report
	$(BIN)/incflat-report --mesh $(DIR)/mesh.art --cones $(DIR)/cones.art --param $(DIR)/param.art \
		$(if $(REPORT_CAND),--candidates $(REPORT_CAND),) $(if $(REPORT_GRID),--grid $(REPORT_GRID),) \
		$(if $(REPORT_QUADS),--quads $(REPORT_QUADS),) --out-dir $(DIR)/report

ifneq ($(GDIR),$(DIR))
# A non-default density: its own report, beside its grid map.
$(GDIR)/report/index.html: $(DIR)/mesh.art $(DIR)/cones.art $(DIR)/param.art $(REPORT_CAND) $(GDIR)/grid.art $(wildcard $(GDIR)/quads.art) $(BIN)/incflat-report
	$(BIN)/incflat-report --mesh $(DIR)/mesh.art --cones $(DIR)/cones.art --param $(DIR)/param.art \
		$(if $(REPORT_CAND),--candidates $(REPORT_CAND),) --grid $(GDIR)/grid.art \
		$(if $(wildcard $(GDIR)/quads.art),--quads $(GDIR)/quads.art,) --out-dir $(GDIR)/report
endif

test:
	$(CARGO) test --workspace --release --locked
	$(MAKE) --no-print-directory e2e
	$(MAKE) --no-print-directory tools-test
	$(MAKE) --no-print-directory grid-eval
	$(MAKE) --no-print-directory python-test
	$(MAKE) --no-print-directory stress STRESS_ARGS=--ci

# End-to-end snapshot of `make run` on three small fixtures, compared with
# tests/snapshots/pipeline/*.txt; `make e2e-update` rewrites them.
.PHONY: e2e e2e-update
e2e: build
	python3 tools/e2e/pipeline_snapshot.py

e2e-update: build
	python3 tools/e2e/pipeline_snapshot.py --update

# The integer-grid map of the double torus and two small shared meshes scored
# by the independent evaluator (integral, seamless, no flipped or degenerate
# triangle, quad count); installs numpy and scipy with pip when missing.
.PHONY: grid-eval
grid-eval: build
	python3 tools/e2e/grid_eval.py

# Unit tests of the Python tools' shared helpers (tools/common.py), with a
# `make run` on the cube to check arap-global's summary-line parser against
# incflat-inspect. INCFLAT_BIN=dir runs them on prebuilt binaries.
.PHONY: tools-test
tools-test: build $(SNAKEMAKE_DEP)
	SNAKEMAKE=$(SNAKEMAKE) python3 -m unittest discover -s tools/tests

# SHA-256 of every artifact and export `make run` writes for the three e2e
# fixtures and the shared fandisk and elephant (tools/e2e/artifact_digests.py):
# record before a refactor, check after it (the refactor changes no numbers).
#   make digests DIGESTS=before.txt ; ... ; make digests-check DIGESTS=before.txt
DIGESTS ?= $(OUT)/digests.txt
.PHONY: digests digests-check
digests: build
	python3 tools/e2e/artifact_digests.py --write $(DIGESTS)

digests-check: build
	python3 tools/e2e/artifact_digests.py --check $(DIGESTS)

# The Python package (crates/incflat-py: pyo3 + numpy, abi3 for Python >= 3.9)
# built by maturin into target/wheels/; maturin is pip-installed when missing.
# python-test installs the wheel into a fresh venv ($(OUT)/python-venv) with
# numpy and pytest only, and runs crates/incflat-py/tests against make run.
.PHONY: python python-test workflow
python: $(MATURIN_DEP)
	rm -f target/wheels/incflat-*.whl
	$(MATURIN) build --quiet --release --locked -m crates/incflat-py/Cargo.toml -o target/wheels

python-test: python build
	rm -rf $(PY_VENV)
	$(PYTHON) -m venv $(PY_VENV)
	$(PY_VENV)/bin/pip install --quiet numpy
	$(PY_VENV)/bin/pip install --quiet target/wheels/incflat-*.whl
	cd /tmp && $(PY_VENV)/bin/python -c "import importlib.metadata as m, incflat; \
		extra = sorted({d.metadata['Name'].lower() for d in m.distributions()} - {'pip', 'setuptools', 'numpy', 'incflat'}); \
		assert not extra, extra; print('incflat', incflat.__version__, 'imports with numpy alone')"
	$(PY_VENV)/bin/pip install --quiet pytest
	cd /tmp && $(PY_VENV)/bin/python -m pytest -q -p no:cacheprovider $(CURDIR)/crates/incflat-py/tests

# The Snakemake workflow (workflow/README.md) on workflow/config.yaml's meshes;
# SNAKEMAKE_ARGS adds options (e.g. --config meshes_glob='dir/*.obj' out=out/x).
# Without snakemake on PATH it is pip-installed into $(OUT)/tools-venv.
SNAKEMAKE_ARGS ?=
workflow: build $(SNAKEMAKE_DEP)
	$(SNAKEMAKE) --cores $(shell nproc) -s workflow/Snakefile --configfile workflow/config.yaml \
		--config out=$(OUT) bin=$(BIN) $(SNAKEMAKE_ARGS)

$(TOOLS_VENV)/bin/snakemake $(TOOLS_VENV)/bin/maturin:
	[ -x $(TOOLS_VENV)/bin/pip ] || $(PYTHON) -m venv $(TOOLS_VENV)
	$(TOOLS_VENV)/bin/pip install --quiet $(if $(filter %/maturin,$@),'maturin>=1.5$(comma)<2',snakemake)

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings

fixtures:
	$(CARGO) run --quiet -p incflat-testkit --bin gen-fixtures -- fixtures/meshes

inspect: $(BIN)/incflat-inspect
	$(BIN)/incflat-inspect $(ART)

clean-out:
	rm -rf $(OUT)

# incflat vs xatlas (tools/compare/compare.py): every clean shared mesh, or
# MESHES="fandisk elephant"; writes $(OUT)/compare/SUMMARY.md. Sets up
# $(OUT)/compare-venv (numpy, scipy, xatlas) on first use; then the quad meshes
# beside Instant Meshes and QuadriFlow (compare-quads below).
MESHES ?=
COMPARE_ARGS ?=
.PHONY: compare
compare: build
	python3 tools/compare/compare.py --out $(OUT)/compare --venv $(OUT)/compare-venv $(if $(strip $(MESHES)),--meshes "$(MESHES)") $(COMPARE_ARGS)
	python3 tools/compare/quads.py --out $(OUT)/compare --venv $(OUT)/compare-venv $(if $(strip $(QUAD_MESHES)),--meshes "$(QUAD_MESHES)")

# Our quad meshes beside Instant Meshes and QuadriFlow (tools/compare/quads.py),
# their targets tuned to our quad count, scored by evalquad: fandisk and kitten
# or QUAD_MESHES="..."; writes $(OUT)/compare/quads.md.
.PHONY: compare-quads
compare-quads: build
	python3 tools/compare/quads.py --out $(OUT)/compare --venv $(OUT)/compare-venv $(if $(strip $(QUAD_MESHES)),--meshes "$(QUAD_MESHES)")

# Corpus run (tools/corpus/corpus.py): make run on every mesh of ../shared/meshes,
# each under a timeout; writes out/corpus/CORPUS.md and corpus.json and fails
# on a crash, timeout, bad or partial output. About 2 min; large/ only with
# CORPUS_ARGS=--with-large (+40 s); CI runs CORPUS_ARGS=--small (small/ and dirty/).
CORPUS_ARGS ?=
.PHONY: corpus
corpus: build
	python3 tools/corpus/corpus.py $(CORPUS_ARGS)

# Generated stress families (incflat-testkit's gen-stress: punched holes, genus
# 20-80, 1:1000 ribbon and cylinder, slivers, offsets and scales, 1000
# components, one triangle, small defects) through make run, each map verified
# by evalparam; writes $(OUT)/stress/stress.md. STRESS_ARGS=--ci: CI's subset.
.PHONY: stress
STRESS_ARGS ?=
stress: build
	python3 tools/stress/stress.py --bin $(BIN) --out $(OUT)/stress $(STRESS_ARGS)

# Mutation fuzzing of every reader of untrusted bytes (tests/tests/fuzz.rs; stable
# Rust, no cargo-fuzz): `make test` runs a quick pass, `make fuzz` a longer one.
FUZZ_SECONDS ?= 60
FUZZ_SEED    ?= 0
.PHONY: fuzz
fuzz:
	INCFLAT_FUZZ_SECONDS=$(FUZZ_SECONDS) INCFLAT_FUZZ_SEED=$(FUZZ_SEED) $(if $(FUZZ_ONLY),INCFLAT_FUZZ_ONLY=$(FUZZ_ONLY),) \
		$(CARGO) test --release --locked -p incflat-e2e --test fuzz fuzz_readers -- --nocapture

# Benchmarks (tools/bench/bench.py): timing, candidates and scaling on the shared
# meshes, run sequentially; writes BENCHMARKS.md. Takes about 6 min on 2 cores.
BENCH_ARGS ?=
.PHONY: bench
bench: build
	python3 tools/bench/bench.py --bin $(BIN) --out BENCHMARKS.md $(BENCH_ARGS)
	python3 tools/bench/grid_bench.py --bin $(BIN) --out BENCHMARKS.md

# Section (k) of BENCHMARKS.md alone: integer-grid maps at three densities on
# fandisk, elephant and kitten, and the stage's time beside arap-global's.
.PHONY: bench-grid
bench-grid: build
	python3 tools/bench/grid_bench.py --bin $(BIN) --out BENCHMARKS.md $(GRID_BENCH_ARGS)
