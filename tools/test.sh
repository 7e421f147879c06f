#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cd "${CREST_BUILD_DIR:-build}"
ctest -j "$(nproc)" --output-on-failure "$@"
