#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, and runs
#   0. the format check (tools/check_format.sh: clang-format 14 and .clang-format),
#   1. the runtime, transport, component and scope tests under ThreadSanitizer (build-tsan/), then
#   2. every test with ctest (build/).
# CREST_SKIP_TSAN=1 skips step 1 (a quicker local run); CI runs both.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
tools/check_format.sh

if [[ ${CREST_SKIP_TSAN:-0} != 1 ]]; then
  tsan_dir=${CREST_TSAN_BUILD_DIR:-build-tsan}
  tsan_tests=(runtime_test transport_test components_test scope_test)
  # -O1 (ThreadSanitizer's documented minimum): the instrumented build is a third of CI's time, and
  # -O1 compiles it about a fifth faster than -O2 (certificate.cpp 62 s against 76 s).
  if [[ ! -f $tsan_dir/build.ninja ]]; then
    cmake -S . -B "$tsan_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCREST_SANITIZE=thread \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
      -DCREST_BUILD_BENCHMARKS=OFF > /dev/null
  fi
  cmake --build "$tsan_dir" -j "$(nproc)" --target "${tsan_tests[@]}"
  # The DDS vendors' Debian libraries are not instrumented: ignore_noninstrumented_modules keeps
  # TSan from reporting their internal memory traffic (it still sees their locks), so every report
  # left is about crest's own code. Any report fails the run (exit code 66).
  export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1 ignore_noninstrumented_modules=1"
  # Each binary gets 15 minutes (they take 1-3): a hang (a vendor's thread spinning, say) fails
  # the run with the binary's name instead of stalling CI.
  for t in "${tsan_tests[@]}"; do
    echo "crest: ThreadSanitizer: $t"
    rc=0
    timeout --kill-after=30 900 "$tsan_dir/tests/$t" --gtest_brief=1 || rc=$?
    if [[ $rc -eq 124 || $rc -eq 137 ]]; then
      echo "crest: ThreadSanitizer: $t hung for 15 minutes (exit $rc); rerun it alone with" \
        "--gtest_filter to see which test" >&2
    fi
    [[ $rc -eq 0 ]] || exit "$rc"
  done
  unset TSAN_OPTIONS
fi

cd "${CREST_BUILD_DIR:-build}"
ctest -j "$(nproc)" --output-on-failure "$@"
