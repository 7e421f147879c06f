#!/usr/bin/env bash
# tools/bench/compare_loop.sh BASE_BUILD_DIR NEW_BUILD_DIR: the controller step and crest simulate's loop
# (bench_loop) of two builds, alternated 6 rounds x 10 repetitions on one core; min and median each.
# The machine is shared: compare the two inside one run, and trust the minimum more than the median.
for r in 1 2 3 4 5 6; do
  for b in baseline current; do
    dir=$([ $b = baseline ] && echo "$1" || echo "$2")
    taskset -c 1 $dir/tools/bench/bench_loop --benchmark_filter='BM_ControllerStep|BM_SimulateLocal' --benchmark_repetitions=10 --benchmark_format=json 2>/dev/null > ${TMPDIR:-/tmp}/crest_bench_${b}_$r.json
  done
done
/usr/bin/python3 - <<'PY'
import json,glob,os,statistics
for b in ['baseline','current']:
    vals={}
    for f in glob.glob(os.environ.get('TMPDIR','/tmp')+f'/crest_bench_{b}_*.json'):
        for x in json.load(open(f))['benchmarks']:
            if x.get('run_type')=='iteration': vals.setdefault(x['name'],[]).append(x['real_time'])
    for n,v in sorted(vals.items()):
        print(f"{b:9s} {n:20s} min {min(v):8.3f} median {statistics.median(v):8.3f} ({len(v)} runs, {'ns' if 'Step' in n else 'ms'})")
PY
