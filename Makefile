# SPDX-License-Identifier: Apache-2.0
# bimproj front door. Every target first installs what is missing (the Debian packages of its
# role, tools/deps/*.txt, and the Python venv), then drives CMake. `make help` lists the targets.

SANITIZE ?= 0
JOBS ?= $(shell nproc)
PREFIX ?= /usr/local
ifeq ($(SANITIZE),1)
BUILD ?= build-asan
CMAKE_FLAGS += -DBIMPROJ_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug
else
BUILD ?= build
endif
# A compiler cache when there is one: a second tree (build-asan, a fresh worktree) of unchanged
# sources is then mostly cache hits instead of a full rebuild on a 2-core machine.
ifneq ($(shell command -v ccache 2>/dev/null),)
CMAKE_FLAGS += -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache
endif

VENV := .venv
BENCH_VENV := .venv-bench
PY := $(CURDIR)/$(VENV)/bin/python
REQS := bindings/python/requirements.txt
DEPS_STAMP := $(BUILD)/.deps-build-ok

.PHONY: all help setup build test demo scenarios install bench reliability fuzz deb package-test clean

all: build

help:
	@echo "make            build everything into $(BUILD)/ (programs in $(BUILD)/bin)"
	@echo "make test       build, then run every test (CTest + pytest); SANITIZE=1 for ASan+UBSan"
	@echo "make demo       build, then run the paper's lab experiment end to end in a private network namespace"
	@echo "                (plan -> publish -> bimprojd + sim -> bimproj run); Table 1 + IoU, report in $(BUILD)/demo/"
	@echo "                SCENARIO=config/scenarios/X.yaml runs another scenario"
	@echo "make scenarios  build, then run every shipped scenario (config/scenarios/) against bimprojd and judge each"
	@echo "                by the thresholds in its file: $(BUILD)/scenarios/summary.md (SCENARIOS=\"a.yaml b.yaml\" for some)"
	@echo "                SEEDS=\"1 2 3\" runs each once per seed and counts confident wrong alignments"
	@echo "make bench      run the benchmarks; JSON results in $(BUILD)/bench/results.json"
	@echo "make reliability  fuzz targets + the bad-files corpus, measured: $(BUILD)/reliability/report.json, report.md"
	@echo "                (FUZZ_RUNS=N executions per fuzz target, default 20000), bimprojd under OS1-64 load"
	@echo "                (LOAD_SECONDS=S per load run, default 120), bad commands, KILLS=N SIGKILLs (default 50)"
	@echo "make fuzz       every libFuzzer target (tests/fuzz) for FUZZ_RUNS executions each (default 1000000), then"
	@echo "                the Hypothesis loader tests with HYPOTHESIS_EXAMPLES each (default 5000): $(BUILD)/fuzz/report.json, report.md"
	@echo "make install    install into PREFIX (default /usr/local), with the host's private Python venv"
	@echo "                (from PyPI, hash-pinned); systemd, sysusers and udev files go where pkg-config says"
	@echo "make deb        Debian packages (payload, host, library, -dev) in $(BUILD)/deb/, judged by lintian"
	@echo "make package-test  install those packages into a fresh Debian 12 minbase chroot and use them (root)"
	@echo "make setup      only install missing Debian packages and the Python venv"
	@echo "make clean      remove build directories and the venv"

# Debian packages per role (tools/deps/ROLE.txt): checked when the list changes, installed
# when missing. `make` needs the build set; test, bench and deb add their own.
$(BUILD)/.deps-%-ok: tools/deps/%.txt tools/setup-deps.sh
	@tools/setup-deps.sh $*
	@mkdir -p $(BUILD) && touch $@

$(VENV)/.ok: $(REQS) | $(DEPS_STAMP)
	@test -x $(PY) || python3 -m venv $(VENV)
	@$(PY) -m pip install -q --disable-pip-version-check -r $(REQS)
	@touch $@

setup: $(DEPS_STAMP) $(VENV)/.ok

$(BUILD)/build.ninja: CMakeLists.txt | setup
	cmake -S . -B $(BUILD) -G Ninja -DBIMPROJ_PYTHON=$(PY) $(CMAKE_FLAGS)

build: setup $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

# Configured again after the test set is in place, so a tree first built without GoogleTest
# gets its tests.
test: setup $(BUILD)/.deps-test-ok $(BUILD)/build.ninja
	@cmake $(BUILD) >/dev/null
	cmake --build $(BUILD) -j $(JOBS)
	@BIMPROJ_BUILD_DIR=$(CURDIR)/$(BUILD) BIMPROJ_TEST_JOBS=$(JOBS) tools/run-tests.sh $(PY)

SCENARIO ?= config/scenarios/lab.yaml
demo: build
	@BUILD=$(BUILD) tools/demo.sh $(SCENARIO)

# Minutes (about a minute per scenario on 2 cores): not part of `make test`, which runs the lab.
scenarios: build
	@BIMPROJ_LIBRARY=$(CURDIR)/$(BUILD)/lib/libbimproj.so.0 BIMPROJ_LCMTYPES_DIR=$(CURDIR)/$(BUILD)/python/bimproj \
	  PYTHONPATH=$(CURDIR)/bindings/python $(PY) tools/run-scenarios.py $(BUILD) $(if $(SEEDS),--seeds "$(SEEDS)") $(SCENARIOS)

# Optional peers of the benchmarks (Open3D): their own venv, a failed install is reported
# by the benchmark as skipped rather than failing `make bench`.
$(BENCH_VENV)/.ok: tools/bench-requirements.txt tools/setup-bench-venv.sh | setup
	@tools/setup-bench-venv.sh $(BENCH_VENV) tools/bench-requirements.txt

# PCL (the bench set) is looked for at configure time: configure again once it is there.
bench: setup $(BUILD)/.deps-test-ok $(BUILD)/.deps-bench-ok $(BUILD)/build.ninja $(BENCH_VENV)/.ok
	@cmake $(BUILD) >/dev/null && cmake --build $(BUILD) -j $(JOBS)
	@BIMPROJ_BUILD_DIR=$(CURDIR)/$(BUILD) BIMPROJ_BENCH_VENV=$(CURDIR)/$(BENCH_VENV) tools/run-bench.sh $(PY)

# Executions per fuzz target: `make reliability` 20,000 by default, `make fuzz` 10^6.
FUZZ_RUNS ?=
HYPOTHESIS_EXAMPLES ?= 5000
# The daemon under load (each load run LOAD_SECONDS; the issue's 10 minutes: LOAD_SECONDS=600),
# the bad-command probe and KILLS supervised SIGKILLs, in private network namespaces.
LOAD_SECONDS ?= 120
KILLS ?= 50
# The fuzz targets need the test set (clang, libFuzzer): configured again once it is there.
reliability: setup $(BUILD)/.deps-test-ok $(BUILD)/build.ninja
	@cmake $(BUILD) >/dev/null && cmake --build $(BUILD) -j $(JOBS)
	@BIMPROJ_LIBRARY=$(CURDIR)/$(BUILD)/lib/libbimproj.so.0 BIMPROJ_LCMTYPES_DIR=$(CURDIR)/$(BUILD)/python/bimproj \
	  PYTHONPATH=$(CURDIR)/bindings/python $(PY) tools/reliability.py $(BUILD) --fuzz-runs $(or $(FUZZ_RUNS),20000) \
	  --load-seconds $(LOAD_SECONDS) --kills $(KILLS)

# Long fuzz runs (docs/reliability.md "Fuzzing"); `make test` runs each target 20,000 times.
fuzz: setup $(BUILD)/.deps-test-ok $(BUILD)/build.ninja
	@cmake $(BUILD) >/dev/null && cmake --build $(BUILD) -j $(JOBS)
	@BIMPROJ_LIBRARY=$(CURDIR)/$(BUILD)/lib/libbimproj.so.0 BIMPROJ_LCMTYPES_DIR=$(CURDIR)/$(BUILD)/python/bimproj \
	  $(PY) tools/fuzz.py $(BUILD) --runs $(or $(FUZZ_RUNS),1000000) --examples $(HYPOTHESIS_EXAMPLES)

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)
	cmake --install $(BUILD) --prefix $(PREFIX) --component host-venv

deb: $(DEPS_STAMP) $(BUILD)/.deps-package-ok
	@JOBS=$(JOBS) tools/make-deb.sh $(BUILD)/deb

package-test: deb
	@tools/package-test.sh $(BUILD)/deb

clean:
	rm -rf build build-asan $(VENV) $(BENCH_VENV)
