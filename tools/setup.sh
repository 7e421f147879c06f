#!/usr/bin/env bash
# Installs the Debian packages crest needs (when missing), configures and builds it in build/.
# Used by tools/demo.sh and tools/test.sh; safe to run again (it only rebuilds what changed).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  libsdp-dev liblapack-dev libblas-dev
  libfastrtps-dev libfastcdr-dev fastddsgen cyclonedds-dev cyclonedds-tools
  libtinyxml2-dev iproute2 procps openssl libssl-dev libcivetweb-dev libjs-chart.js
  libgtest-dev libgmock-dev libbenchmark-dev clang-format
  gnuplot-nox python3 python3-numpy python3-scipy chromium chromium-driver rt-tests
  octave octave-signal systemd
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# fastddsgen runs on Java but does not depend on a runtime package.
command -v java > /dev/null || missing+=(openjdk-17-jre-headless)
if ((${#missing[@]})); then
  echo "crest: installing Debian packages: ${missing[*]}"
  if [[ $(id -u) -eq 0 ]]; then sudo=(); elif command -v sudo > /dev/null; then sudo=(sudo); else
    echo "crest: need root (or sudo) to apt-get install: ${missing[*]}" >&2; exit 2
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${CREST_BUILD_DIR:-build}
if [[ ! -f $build_dir/build.ninja ]]; then
  # Line tables only (-g1): backtraces and profiles keep file and line, and the build takes about
  # 30 % less compile time than with full debug info. Configure a build of your own with
  # -DCMAKE_BUILD_TYPE=Debug (or RelWithDebInfo) to step through variables in gdb.
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
fi
cmake --build "$build_dir" -j "$(nproc)"
