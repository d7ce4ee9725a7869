# weirlab: SPH and OpenFOAM models of a sharp-crested weir (Lodomez et al. 2014).
# `make` lists the targets. Variables (override on the command line, e.g. make run-sph CASE=B1 DX=0.02):
CASE     ?= A2        # Table 1 case: A1 A2 A3 B1 B2 (sets Q and Z); Q/Z below override it
Q        ?=           # discharge [m^3/s] over the 0.2 m flume (2D runs carry q = Q / 0.2 m); empty: from CASE
Z        ?=           # initial water depth above the reservoir floor [m]; empty: from CASE
DX       ?= 0.04      # SPH particle spacing [m] (the paper: 0.01)
DOMAIN   ?= trim      # SPH domain: full (the paper's) or trim (see README, "Model only what the scene requires")
START    ?=           # SPH start: table (the reservoir at rest at depth Z) or weir_equations (warm); empty: the scene's
FROM     ?=           # SPH start from this run's last state (same discharge, e.g. a coarse settled run), mapped onto DX
CELL     ?= 0.04      # OpenFOAM base cell size [m]
NP       ?= 1         # OpenFOAM MPI ranks (>1: decomposePar + mpirun + reconstructPar)
THREADS  ?= 2         # OpenMP threads for the SPH core
T_END    ?=           # simulated time [s]; empty: the scene's default
AFTER    ?=           # SPH: the steady rule may hold from this simulated time on [s]; empty: the start's own (sph/WEIR.md)
MACH     ?=           # SPH: the speed-of-sound lever v_fall / c0 [-], 0.1 to 0.5; empty: the rule's 0.1 (c0 = 10 v_fall, sph/WEIR.md)
REFINE   ?=           # SPH: particles of DX / 2 over the crest (REFINE heads upstream of the plate) and the jet [-]; empty: one level (sph/WEIR.md)
REFINE_DEPTH ?=       # SPH, with REFINE: the refined crest zone ends REFINE_DEPTH heads below the crest [-]; empty: at the floor
RUN      ?=           # run directory; empty: runs/<solver>/<case>-<resolution>
OUT      ?= reports/default   # report directory
JOBS     ?= 1         # make rating, make sweep, make weir-runs: runs at a time (Dask workers, studies/engine.py)
BASELINE ?=           # make bench: another build of the SPH core to time beside this one (an older commit's build/sph)

PY      := .venv/bin/python
CC      ?= gcc
# -fno-trapping-math: GCC may then if-convert the kernels' "q < 2 ?" selects, and the pair loops' omp simd
# loops vectorise (with trapping math it sinks the terms into the branch and leaves them scalar); the core
# never reads the floating-point exception flags (non-finite states are checked explicitly)
CFLAGS  ?= -std=c99 -O3 -march=native -fno-trapping-math -Wall -Wextra -pedantic -fopenmp
LDLIBS  := -lcjson -lm
SPH_SRC := $(filter-out sph/main.c,$(wildcard sph/*.c))
SPH_HDR := $(wildcard sph/*.h) sph/schemes.def
# generated, never committed: build/scene_keys.h (the scene.json rows scene.c checks, from sph/scene_keys.toml by
# sph/schema.py) and build/gen/schemes_combos.h (the pair-loop instantiations, from sph/schemes.def)
GEN_HDR := build/scene_keys.h build/gen/schemes_combos.h
GEN_INC := -Isph -Ibuild -Ibuild/gen
C_TESTS := $(patsubst tests/c/%.c,build/%,$(wildcard tests/c/test_*.c))
# the core and the C tests under AddressSanitizer + UndefinedBehaviorSanitizer (+ float-cast-overflow, which
# -fsanitize=undefined leaves out); the first finding aborts (-fno-sanitize-recover)
ASAN_CFLAGS := -std=c99 -O1 -g -fno-omit-frame-pointer -Wall -Wextra -pedantic -fopenmp \
  -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
ASAN_TESTS := $(patsubst tests/c/%.c,build/asan/%,$(wildcard tests/c/test_*.c))
ASAN_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:exitcode=86 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  OMP_NUM_THREADS=1

.DEFAULT_GOAL := help
.PHONY: help setup build test test-c test-py test-slow test-asan test-asan-c fuzz fuzz-core lock run-sph run-foam report sweep bench validation weir-runs rating clean

help:  ## list the targets
	@awk 'BEGIN{FS=":.*## "} /^[a-z][a-z-]*:.*## /{printf "  make %-10s %s\n", $$1, $$2}' $(MAKEFILE_LIST)
	@echo "Variables: CASE Q[m^3/s] Z[m] DX[m] DOMAIN START FROM CELL[m] NP THREADS T_END[s] AFTER[s] MACH REFINE REFINE_DEPTH RUN OUT JOBS (see the top of Makefile)"

.venv/.installed: pyproject.toml requirements.lock scripts/setup.sh
	scripts/setup.sh

lock:  ## re-resolve the Python dependencies from pyproject.toml and rewrite requirements.lock (then make setup)
	@d=$$(mktemp -d) && python3 -m venv $$d/venv && $$d/venv/bin/pip install -q --disable-pip-version-check '.[test]' \
	  && { echo "# Python packages the tests passed with, pinned (scripts/setup.sh installs exactly these; make lock re-resolves"; \
	       echo "# them from pyproject.toml's ranges and rewrites this file)."; \
	       $$d/venv/bin/pip freeze --exclude weirlab; } > requirements.lock.tmp && mv requirements.lock.tmp requirements.lock; \
	  rc=$$?; rm -rf $$d; exit $$rc

setup: .venv/.installed  ## install what is missing (Debian packages, .venv); idempotent

build: build/sph $(C_TESTS)  ## build the SPH core (build/sph, with build/scene_keys.h from sph/scene_keys.toml) and its C unit tests

build/scene_keys.h: sph/scene_keys.toml sph/schema.py sph/schemes.def sph/sph.h sph/run.h
	@mkdir -p build
	python3 sph/schema.py c-header sph/scene_keys.toml -o $@

build/gen/schemes_combos.h: sph/schemes.def sph/schemes_combos.awk
	@mkdir -p build/gen
	awk -f sph/schemes_combos.awk sph/schemes.def > $@.tmp && mv $@.tmp $@

build/sph: sph/main.c $(SPH_SRC) $(SPH_HDR) $(GEN_HDR) Makefile | .venv/.installed
	@mkdir -p build
	$(CC) $(CFLAGS) $(GEN_INC) -o $@ sph/main.c $(SPH_SRC) $(LDLIBS)

build/test_%: tests/c/test_%.c $(SPH_SRC) $(SPH_HDR) $(GEN_HDR) Makefile | .venv/.installed
	@mkdir -p build
	$(CC) $(CFLAGS) $(GEN_INC) -o $@ $< $(SPH_SRC) $(LDLIBS)

test: build .venv/.installed  ## all fast tests: C unit tests (plain and under ASan + UBSan), then pytest (what CI runs)
	@$(MAKE) --no-print-directory test-c
	@$(MAKE) --no-print-directory test-asan-c
	$(PY) -m pytest -q

test-c: $(C_TESTS)  ## C unit tests of the SPH core
	@set -e; for t in $(C_TESTS); do echo "== $$t"; $$t; done

test-slow: build .venv/.installed  ## long runs and the extremes (pytest -m slow)
	$(PY) -m pytest -q -m slow

fuzz: build .venv/.installed  ## every fuzz test: the fast slices and the full runs (-m fuzz; front ends and core)
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -s -m 'fuzz or not fuzz' $(wildcard tests/test_fuzz_*.py)

build/asan/sph: sph/main.c $(SPH_SRC) $(SPH_HDR) $(GEN_HDR) | .venv/.installed
	@mkdir -p build/asan
	$(CC) $(ASAN_CFLAGS) $(GEN_INC) -o $@ sph/main.c $(SPH_SRC) $(LDLIBS)

build/asan/test_%: tests/c/test_%.c $(SPH_SRC) $(SPH_HDR) $(GEN_HDR) | .venv/.installed
	@mkdir -p build/asan
	$(CC) $(ASAN_CFLAGS) $(GEN_INC) -o $@ $< $(SPH_SRC) $(LDLIBS)

test-asan-c: $(ASAN_TESTS)  ## the C unit tests under ASan + UBSan (+ float-cast-overflow): the fast part of test-asan
	@set -e; for t in $(ASAN_TESTS); do echo "== $$t"; $(ASAN_ENV) $$t; done

test-asan: build/asan/sph $(ASAN_TESTS) .venv/.installed  ## C tests, a short weir run and the fuzz slice under ASan + UBSan
	@set -e; for t in $(ASAN_TESTS); do echo "== $$t"; $(ASAN_ENV) $$t; done
	@echo "== weir A2, dx 0.08 m, 0.3 s under build/asan/sph"
	rm -rf build/asan/weir-run
	$(ASAN_ENV) SPH_CORE=build/asan/sph $(PY) -m sph weir --case A2 --dx 0.08 --t-end 0.3 --fixed --threads 1 \
	  --quiet -o build/asan/weir-run
	@echo "== fuzz slice of scene.json, refusals, signals, full disks and restart under build/asan/sph"
	$(ASAN_ENV) SPH_FUZZ_CORE=build/asan/sph SPH_TEST_CORE=build/asan/sph $(PY) -m pytest -q -p no:cacheprovider \
	  tests/test_fuzz_core.py tests/test_core_robustness.py

fuzz-core: build/sph .venv/.installed  ## the full fuzz run of the core's scene.json (>= 5,000 cases; pytest -m fuzz)
	$(PY) -m pytest -q -m fuzz tests/test_fuzz_core.py

run-sph: build/sph .venv/.installed  ## SPH weir run (default: A2, coarse, trimmed domain, until the head settles)
	$(PY) -m sph weir --case $(CASE) $(if $(strip $(Q)),--Q $(Q)) $(if $(strip $(Z)),--z $(Z)) --dx $(DX) \
	  --domain $(DOMAIN) --threads $(THREADS) $(if $(strip $(START)),--start $(START)) \
	  $(if $(strip $(FROM)),--from $(FROM)) $(if $(strip $(AFTER)),--steady-after $(AFTER)) $(if $(strip $(MACH)),--mach $(MACH)) $(if $(strip $(REFINE)),--refine $(REFINE)) $(if $(strip $(REFINE_DEPTH)),--refine-depth $(REFINE_DEPTH)) \
	  $(if $(strip $(T_END)),--t-end $(T_END)) $(if $(strip $(RUN)),-o $(RUN)) --force

run-foam: .venv/.installed  ## OpenFOAM interFoam weir run (default: A2, coarse)
	$(PY) -m foam_cases --case $(CASE) $(if $(strip $(Q)),--Q $(Q)) $(if $(strip $(Z)),--z $(Z)) --cell $(CELL) \
	  --np $(NP) $(if $(strip $(T_END)),--t-end $(T_END)) $(if $(strip $(RUN)),-o $(RUN)) --force

report: build/sph .venv/.installed  ## the main job: coarse SPH + coarse OpenFOAM runs (when missing), then the report
	@test -f runs/sph/A2-dx0.04-trim/summary.json || $(MAKE) --no-print-directory run-sph
	@test -f runs/foam/A2-cell0.04/summary.json || $(MAKE) --no-print-directory run-foam
	$(PY) -m compare runs/sph/A2-dx0.04-trim runs/foam/A2-cell0.04 -o $(OUT)

sweep: build/sph .venv/.installed  ## speed-accuracy ladder of both solvers, and its report page (JOBS=N rungs at a time)
	$(PY) -m studies sweep --threads $(THREADS) --jobs $(JOBS) -o reports/sweep

weir-runs: build/sph .venv/.installed  ## SPH weir runs for the validation page: Table 1 + 56/133/200 l/s at DX (a list) into runs/sph/
	$(PY) -m studies weir-runs --dx $(DX) --domain $(DOMAIN) --threads $(THREADS) --jobs $(JOBS) $(if $(strip $(START)),--start $(START)) \
	  $(if $(strip $(REFINE)),--refine $(REFINE)) $(if $(strip $(REFINE_DEPTH)),--refine-depth $(REFINE_DEPTH))

validation: .venv/.installed  ## docs/validation.md: every head of the runs in runs/, against the weir equations at the run's P
	$(PY) -m compare validation

rating: build/sph .venv/.installed  ## the rating curve (56-200 l/s, SPH + VOF, runs reused when found) and its page in reports/rating/ (JOBS=N at a time)
	$(PY) -m studies.rating --jobs $(JOBS) --dx $(DX) --domain $(DOMAIN) --cell $(CELL) $(if $(strip $(START)),--start $(START))

bench: build/sph  ## SPH throughput (particle-steps/s per thread count, 2-thread speed-up; BASELINE=core: against it); not a test
	$(PY) -m sph bench $(if $(strip $(BASELINE)),--baseline $(BASELINE))

clean:  ## remove build products (build/, runs/, reports/); keeps .venv
	rm -rf build runs reports
