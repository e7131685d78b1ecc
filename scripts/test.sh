#!/usr/bin/env bash
# Installs what is missing, builds everything (tests and benchmarks) and runs the whole test suite:
# first a Release build (GCC), then the same suite under AddressSanitizer +
# UndefinedBehaviorSanitizer in a second build directory (clang, with the fuzzers). Benchmarks are
# built, never run here.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs"

# Mesa's llvmpipe and libglvnd keep process-lifetime allocations that LeakSanitizer would report
# as leaks; they are not ours (suppressions in scripts/lsan.supp).
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$(pwd)/scripts/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The sanitizer build uses clang so that the same build also carries the libFuzzer targets (run
# for 60 s each as tests, label "fuzz").
CC=clang CXX=clang++ cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRIDLIGHT_SANITIZE=ON \
  -DGRIDLIGHT_FUZZ=ON -DGRIDLIGHT_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j "$jobs"
ctest --test-dir build-asan --output-on-failure -j "$jobs" -LE fuzz
# The fuzzers last (label "fuzz", 60 s each, side by side): alone on the machine, so that an
# input slower than their per-input timeout is the input's fault, not the load's.
ctest --test-dir build-asan --output-on-failure -j 2 -L fuzz
