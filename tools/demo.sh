#!/usr/bin/env bash
# The main job: installs what is missing, builds, designs the paper's Table I controller and
# writes its report (markdown, JSON, controller file, Bode plots) to a folder it prints.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
crest=${CREST_BUILD_DIR:-build}/tools/crest
out=${1:-report}
mkdir -p "$out"
"$crest" design deploy/designs/paper_table1.yaml --out "$out/design"
"$crest" bode deploy/designs/paper_table1.yaml --p 1,0.75,0.5,0.25,0 --out "$out/design/bode_p_sweep.svg"
"$crest" bode deploy/designs/paper_table1.yaml --p 1,0.75,0.5,0.25,0 --without-delay \
  --f-max-hz 5000 --out "$out/design/bode_p_sweep_without_delay.svg"
echo
echo "report: $(cd "$out" && pwd)/design/report.md"
