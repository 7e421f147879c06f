#!/usr/bin/env bash
# The main job: installs what is missing, builds, then
#   1. designs the paper's Table I controller (CRONE-1, lag reset, gamma = 0.5, p = 0.5), certifies
#      it and writes its design report with Bode plots;
#   2. runs the distributed closed loop on this host: the five components as separate processes
#      over Cyclone DDS in lockstep (deploy/local.yaml: 1.2 s of a 20 kHz loop, a tracking burst,
#      then a stepped-sine identification);
#   3. writes the run's report: the record against the same loop computed in one process, the
#      tracking error, and S, T, L measured against the describing-function prediction.
# Usage: tools/demo.sh [OUT_DIR]   (default: report/)
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
crest=${CREST_BUILD_DIR:-build}/tools/crest
out=${1:-report}
deploy=deploy/local.yaml
mkdir -p "$out/design" "$out/run"

echo "== 1. design (crest design) =="
"$crest" design deploy/designs/paper_table1.yaml --out "$out/design"
"$crest" bode deploy/designs/paper_table1.yaml --p 1,0.75,0.5,0.25,0 --out "$out/design/bode_p_sweep.svg"
"$crest" bode deploy/designs/paper_table1.yaml --p 1,0.75,0.5,0.25,0 --without-delay \
  --f-max-hz 5000 --out "$out/design/bode_p_sweep_without_delay.svg"

echo
echo "== 2. distributed closed loop (crest launch $deploy) =="
# A domain of its own so that a second demo (or a test) on this host does not cross it.
domain=${CREST_DEMO_DOMAIN:-$((20 + RANDOM % 80))}
"$crest" launch "$deploy" --domain "$domain" --force --record "$out/run/loop.csv" --run-dir "$out/run" --json \
  > "$out/run/launch.json" 2> "$out/run/launch.log" || {
  echo "crest launch failed; its log ($out/run/launch.log) ends with:" >&2
  tail -n 20 "$out/run/launch.log" >&2
  exit 1
}
/usr/bin/env python3 - "$out/run/launch.json" << 'EOF' 2> /dev/null || cat "$out/run/launch.json"
import json, sys
j = json.load(open(sys.argv[1]))
print(f"{j['recorded']} samples in {j['wall_s']:.2f} s wall time ({j['samples_per_s']:.0f} samples/s with start-up, "
      f"{j['run_samples_per_s']:.0f} samples/s running)")
for p in j["processes"]:
    print(f"  {p['name']:<11} {'ok' if p['ok'] else 'FAILED'}")
EOF

echo
echo "== 3. run report (crest report) =="
"$crest" report "$deploy" --run-dir "$out/run"
echo
echo "design report: $(cd "$out" && pwd)/design/report.md"
echo "run report:    $(cd "$out" && pwd)/run/report.md"
