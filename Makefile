# Every target creates or reuses .venv itself, installing the project with the exact pins of
# constraints.txt.  `make study` and `make test` are the two commands a user needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
STUDY  ?= results/paper
# the reading family of `make study` (see the study target); install warms its kernels
FAMILY := paper topsis-minmax heading-goal constraint-printed flight-pid clean closest

export RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER := 0   # node IP 127.0.0.1: loopback-only listeners
export RAY_AUTH_MODE ?= disabled                 # explicit; use 'token' for a shared cluster
export RAY_USAGE_STATS_ENABLED := 0
export OMP_NUM_THREADS := 1                      # Ray sets 1 in workers; match it in serial runs
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
# The numba kernel cache is not set here: the project chooses it itself when imported
# (planner/kernel_cache.py: build/numba-cache in a checkout, unless NUMBA_CACHE_DIR is set), so
# `make install`'s warm-up fills the folder that `.venv/bin/python -m pipeline ...` reads too.
export PYTHONHASHSEED := 0

.PHONY: install system-deps test test-fast integration test-system lint
.PHONY: study smoke report sql bench verify clean index sweep benchmark archives

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[dev]'
	$(PY) -m pipeline.warm configs/smoke.toml $(FAMILY:%=configs/%.toml)   # every kernel they use, into the kernel cache
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# System packages the suite can use, installed only when asked (CI calls this before `make
# test`; no test target installs anything): Debian's Chromium, which the browser test
# (tests/system/test_report_html_browser.py) drives through Playwright's Python package (a dev
# extra; Playwright never downloads a browser here). As root it runs apt-get; elsewhere it
# prints the command, and without Chromium the browser test skips and says why.
system-deps:
	@if [ -x /usr/bin/chromium ]; then \
	  echo "system-deps: /usr/bin/chromium is installed (the browser test runs)"; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "system-deps: installing Debian's chromium package for the browser test (apt-get)"; \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } \
	    >/dev/null 2>&1 || echo "system-deps: chromium could not be installed (the test skips)"; \
	else \
	  echo "system-deps: not root: for the browser test run 'sudo apt-get install chromium'"; \
	fi

# The tiers (docs/testing.md): tests/ is the unit tier, tests/integration/ and tests/system/
# the marked ones. `make test` runs them all, in one process (what CI runs); `make test-fast`
# the unit tier on every core (pytest-xdist, one file per worker at a time), with its slowest
# tests and its wall and CPU time.
UNIT := -m "not integration and not system"

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest

test-fast: SHELL := /bin/bash
test-fast: $(STAMP)
	$(VENV)/bin/ruff check .
	TIMEFORMAT='test-fast: %R s wall, %U s user + %S s system CPU'; \
	  time $(PY) -m pytest $(UNIT) -n auto --dist loadfile --durations=15

integration: $(STAMP)
	$(PY) -m pytest -m integration

test-system: $(STAMP)
	$(PY) -m pytest -m system

# The reading family: the paper as written, one study per contested reading, the clean
# protocol. `make study` runs every study not yet complete, reports each, then writes the index
# results/README.md (docs/design.md section 6).
study: $(STAMP)
	$(PY) -m pipeline run $(FAMILY:%=configs/%.toml)   # one Ray session for all seven
	$(PY) -m pipeline report $(FAMILY:%=results/%)
	$(PY) -m pipeline index results

smoke: $(STAMP)
	$(PY) -m pipeline run configs/smoke.toml --out results/smoke

report: $(STAMP)
	$(PY) -m pipeline report $(STUDY) $(if $(GIF),--gif)

index: $(STAMP)
	$(PY) -m pipeline index results

# The budget sweep: paper and closest at 10x10 ... 100x200 (results/sweep/README.md).
sweep: $(STAMP)
	$(PY) -m pipeline sweep --out results/sweep

# The benchmark over the dyn3d suite: 60 instances x 6 algorithms x 5 runs (docs/suite.md
# section 9); complete missions are skipped, so a second run only rebuilds the report.
benchmark: $(STAMP)
	$(PY) -m pipeline run configs/benchmark.toml --out results/benchmark
	$(PY) -m pipeline report results/benchmark

# Reference archives for a release: the paper study and the benchmark, one file each
# (results/paper.zip, results/benchmark.zip; `archive` prints each file's sha256 to publish).
# Run `make study` and `make benchmark` first.
archives: $(STAMP)
	$(PY) -m pipeline archive results/paper
	$(PY) -m pipeline archive results/benchmark

sql: $(STAMP)
	@test -n "$(Q)" || { echo 'usage: make sql Q="SELECT ..." [STUDY=results/paper]'; exit 2; }
	$(PY) -m pipeline sql $(STUDY) "$(Q)"

bench: $(STAMP)
	$(PY) benchmarks/bench_waypoint.py
	$(PY) benchmarks/bench_flight.py
	$(PY) benchmarks/validate_zdt.py
	$(PY) benchmarks/bench_study.py
	$(PY) benchmarks/bench_report.py
	$(PY) benchmarks/bench_family.py

verify: $(STAMP)
	$(PY) -m pipeline verify $(STUDY)

clean:
	rm -rf results build .pytest_cache .ruff_cache
