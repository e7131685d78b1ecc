#!/usr/bin/env bash
# ThreadSanitizer run of the C ABI's threading promise: four sessions on four threads
# (CApiSessionThreads.FourSessionsOnFourThreadsMatchASingleSession), in a clang
# -fsanitize=thread build of just that test (build-tsan). Not part of scripts/test.sh: the CI's
# time budget has no room for a third build. Reports from uninstrumented libraries that are not
# ours are suppressed in scripts/tsan.supp, each with the reason.
#   bash scripts/tsan.sh            (GRIDLIGHT_JOBS=N to limit the build's parallel jobs)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${GRIDLIGHT_JOBS:-$(nproc)}
CC=clang CXX=clang++ cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRIDLIGHT_SANITIZE=thread \
  -DGRIDLIGHT_FUZZ=OFF -DGRIDLIGHT_BUILD_BENCHMARKS=OFF
cmake --build build-tsan -j "$jobs" --target capi_session_test
# halt_on_error: the first report fails the run (exit 66), not only the summary at exit.
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=$(pwd)/scripts/tsan.supp"
build-tsan/capi/capi_session_test --gtest_filter='CApiSessionThreads.*'
echo "tsan.sh: ThreadSanitizer found no race in 4 sessions on 4 threads"
