# Front door of mecanum. Every target installs missing Debian packages first
# (scripts/deps.sh is idempotent), then builds into build/.
#   make demo    - the main job
#   make test    - the whole suite: release build + ASan/UBSan build
#   make build   - release build only (build/bin/mecanum)
#   make bench   - Google Benchmark suites
#   make format  - apply clang-format;  make format-check - verify it

SHELL := /bin/bash
.DEFAULT_GOAL := build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
SOURCES = $(shell git ls-files '*.cpp' '*.hpp' '*.h' 2>/dev/null)

.PHONY: deps build build-asan test test-release test-asan demo bench format format-check clean

deps:
	@bash scripts/deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

build-asan: deps
	@cmake --preset debug-asan >/dev/null
	@cmake --build --preset debug-asan -j $(JOBS)

test-release: build
	@ctest --preset release

test-asan: build-asan
	@ctest --preset debug-asan

test: format-check test-release test-asan

demo: build
	@./build/bin/mecanum demo

bench: build
	@./build/bin/mecanum-bench --benchmark_min_time=0.3 --benchmark_repetitions=5 --benchmark_report_aggregates_only=true $(BENCH_ARGS)
	@if [ -x build/bin/mecanum-compare-planners ]; then ./build/bin/mecanum-compare-planners 200; fi

format: deps
	@clang-format -i $(SOURCES)

format-check: deps
	@clang-format --dry-run --Werror $(SOURCES) && echo "format-check: ok"

clean:
	rm -rf build
