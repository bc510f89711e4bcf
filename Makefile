# Front door of mecanum. Every target installs missing Debian packages first
# (scripts/deps.sh is idempotent), then builds into build/.
#   make demo    - the main job;  make demo PIL=1 - the same on the real firmware binary in simavr
#   make console - the simulated lab with the operator console (prints its URL; Ctrl-C ends)
#   make test    - the whole suite: release build + ASan/UBSan build
#   make build   - release build only (build/bin/mecanum)
#   make bench   - Google Benchmark suites
#   make firmware - build/firmware/mecanum-fw.elf/.hex;  make flash PORT=/dev/ttyUSB0
#   make format  - apply clang-format;  make format-check - verify it

SHELL := /bin/bash
.DEFAULT_GOAL := build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
SOURCES = $(shell git ls-files --cached --others --exclude-standard '*.cpp' '*.hpp' '*.h' 2>/dev/null)

PORT ?= /dev/ttyUSB0
FLASH_BAUD ?= 115200

.PHONY: deps build build-asan test test-release test-asan demo console bench firmware flash format format-check clean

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

firmware: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release --target firmware

# Arduino bootloader: 115200 baud on an Uno-style board, 57600 on older ones (FLASH_BAUD=57600).
flash: firmware
	avrdude -p atmega328p -c arduino -P $(PORT) -b $(FLASH_BAUD) -D -U flash:w:build/firmware/mecanum-fw.hex:i

# PIL=1: processor in the loop, the simulated vehicle runs build/firmware/mecanum-fw.elf (built by build).
# The AVR runner has no sonar bus on the binary's pins yet: its sensors would read dead (fail safe).
DEMO_ARGS = $(if $(filter 1,$(PIL)),--firmware build/firmware/mecanum-fw.elf)
demo: build
	@./build/bin/mecanum demo $(DEMO_ARGS)

console: build
	@./build/bin/mecanum demo --interactive

bench: build
	@./build/bin/mecanum-bench --benchmark_min_time=0.3 --benchmark_repetitions=5 --benchmark_report_aggregates_only=true $(BENCH_ARGS)
	@if [ -x build/bin/mecanum-compare-planners ]; then ./build/bin/mecanum-compare-planners 200; fi

format: deps
	@clang-format -i $(SOURCES)

format-check: deps
	@clang-format --dry-run --Werror $(SOURCES) && echo "format-check: ok"

clean:
	rm -rf build
