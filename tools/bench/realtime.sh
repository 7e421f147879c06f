#!/usr/bin/env bash
# Realtime figures (a benchmark, not a test).
#   tools/bench/realtime.sh [composed_seconds=60] [rates="3000 4000 5000 8000 10000"] [seconds=10] [composed_rates="20000"]
# runs crest bench realtime on deploy/composed-all.yaml and composed.yaml at composed_rates, and
# on deploy/local-realtime.yaml (five processes) at rates on each DDS backend: each beside the
# raw-UDP floor loop and cyclictest at the same rate and priority (see crest bench realtime --help).
#   tools/bench/realtime.sh scope [seconds=10] [rate=4000] [pairs=3] [priority=0] [clients="poll browser capped"]
# The second form measures what the live scope costs the loop: local-realtime.yaml on Cyclone DDS
# (at its priority 0, the normal scheduler, or at the SCHED_FIFO priority given: its rate loops
# there, the middleware's threads one below)
# without crest launch --scope, with it and a client making the page's requests (one keep-alive
# connection: the server's cost), and with it and the page in headless chromium (the browser's
# cost too, on this host), and with the browser capped at a tenth of a core (a CPU cgroup), in
# turn, pairs times; the same figures per run and the clients' rates.
# CREST_BENCH_LOOP_CPUS and CREST_BENCH_CLIENT_CPUS (taskset lists, e.g. 1 and 0) pin the loop's
# processes (the launcher and every process it starts) and the scope's client (chromium and all its
# processes) to cores of their own, as deploy/README's "Tuning a real-time host" isolates them.
# Per run: the stage's deadline misses (ticks whose command, from D samples before, had not come:
# the value before held) and rate-loop wake-ups more than a period late, both per million ticks; the rate loop's wake-up
# lateness (period jitter); the encoder-to-drive latency; the controller's step time.
set -euo pipefail
cd "$(dirname "$0")/../.."
crest=build/tools/crest
deploy=$PWD/deploy
composed_s=${1:-60}
rates=${2:-"3000 4000 5000 8000 10000"}
seconds=${3:-10}
composed_rates=${4:-20000}
loop_pin=() client_pin=()
[[ -n ${CREST_BENCH_LOOP_CPUS:-} ]] && loop_pin=(taskset -c "$CREST_BENCH_LOOP_CPUS")
[[ -n ${CREST_BENCH_CLIENT_CPUS:-} ]] && client_pin=(taskset -c "$CREST_BENCH_CLIENT_CPUS")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A copy of a deploy file at another rate and bus, its relative paths made absolute.
variant() {  # file rate bus -> path
  local lock=false
  ((${priority:-0} > 0)) && lock=true
  sed -e "s#^sample_rate_hz: .*#sample_rate_hz: $2#" -e "s#bus: cyclonedds#bus: $3#g" \
      -e "s#^realtime: { priority: 0, lock_memory: false }#realtime: { priority: ${priority:-0}, lock_memory: $lock }#" \
      -e "s#: params/#: $deploy/params/#" -e "s#^qos_dir: qos#qos_dir: $deploy/qos#" "$deploy/$1" > "$tmp/$1.$2.$3.yaml"
  echo "$tmp/$1.$2.$3.yaml"
}

run() {  # file rate bus seconds [more crest launch arguments]
  local file log
  file=$(variant "$1" "$2" "$3")
  log=$tmp/log
  "${loop_pin[@]}" "$crest" launch "$file" --domain 99 --duration-s "$4" --run-dir "$tmp/run" --force "${@:5}" > "$tmp/out" 2> "$log" || { echo "  (the run failed:)"; grep -E "FAILED|warning" "$tmp/out" "$log" | head -3; }
  local periods late wake latency step cpu
  # (the emulator's rate loop is the one at the sample rate: the actuator's watchdog ticks at 1 kHz)
  # The stage's summary: "N ticks at a latency budget of D samples: M deadline misses (...)".
  periods=$(grep -o '[0-9]* ticks at a latency budget' "$log" | head -1 | awk '{print $1}' || true)
  late=$(grep -o 'samples: [0-9]* deadline misses' "$log" | head -1 | awk '{print $2}' || true)
  wake=$(grep "rate loop at $2 Hz" "$log" | head -1 | sed 's/.*: \([0-9]*\) periods late by more than a period; lateness of the wake-ups \(.*\)/\1 missed; lateness \2/' || true)
  latency=$(grep -o 'encoder-to-drive latency.*' "$log" | sed 's/.*here) //' || true)
  step=$(grep -o 'reset_controller: step time .*' "$log" | sed 's/reset_controller: step time //' || true)
  cpu=$(grep -o 'CPU: .*' "$tmp/out" | sed 's/CPU: //' || true)
  printf '%s at %s Hz on %s, %s s: %s ticks, deadline misses %s (%.0f per million); rate loop %s\n' "$1" "$2" "$3" "$4" \
    "${periods:-?}" "${late:-?}" "$(awk -v l="${late:-0}" -v p="${periods:-1}" 'BEGIN{print 1e6*l/p}')" "${wake:-?}"
  printf '    encoder-to-drive %s\n    controller step %s\n    CPU %s\n' "${latency:-?}" "${step:-?}" "${cpu:-?}"
  [ -n "$periods" ] || tail -5 "$log"
}

# A CPU cgroup for the capped browser, its quota set (cgroup v2 cpu.max, else v1 cfs): its path.
browser_quota=0.1
cpu_group() {
  local g quota_us
  quota_us=$(awk -v q="$browser_quota" 'BEGIN{printf "%d", q * 100000}')
  if [[ -f /sys/fs/cgroup/cgroup.controllers ]] && grep -qw cpu /sys/fs/cgroup/cgroup.controllers; then
    g=/sys/fs/cgroup/crest-scope-browser
    mkdir -p "$g" && echo "$quota_us 100000" > "$g/cpu.max" || return 1
  elif [[ -d /sys/fs/cgroup/cpu ]]; then
    g=/sys/fs/cgroup/cpu/crest-scope-browser
    mkdir -p "$g" && echo 100000 > "$g/cpu.cfs_period_us" && echo "$quota_us" > "$g/cpu.cfs_quota_us" || return 1
  else
    return 1
  fi
  echo "$g"
}

# A process and all its descendants into a cgroup (children forked later inherit it).
move_tree() {  # pid group
  local child
  for child in $(pgrep -P "$1" || true); do move_tree "$child" "$2"; done
  echo "$1" > "$2/cgroup.procs" 2>/dev/null || true
}

if [[ ${1:-} == scope ]]; then
  seconds=${2:-10}; rate=${3:-4000}; pairs=${4:-3}; priority=${5:-0}; clients=${6:-poll browser capped}
  echo "== local-realtime.yaml at $rate Hz, priority $priority, loop on cores ${CREST_BENCH_LOOP_CPUS:-any}, client on ${CREST_BENCH_CLIENT_CPUS:-any}, $seconds s: without the scope, with it and the page's requests from one client (poll), with it and the page in headless chromium (browser), the same with chromium capped at $browser_quota of a core (capped); clients at idle priority; load average $(cut -d' ' -f1-3 /proc/loadavg)"
  for ((i = 1; i <= pairs; i++)); do
    echo "-- without the scope"
    run local-realtime.yaml "$rate" cyclonedds "$seconds"
    for client in $clients; do
      echo "-- with crest launch --scope and the $client client"
      port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
      # A browser is started (a few seconds of both cores) before the run, as an engineer's is.
      # capped: the browser in a CPU cgroup with a quota of $browser_quota of one core (what
      # deploy/README advises when the page must be opened on the realtime host itself).
      # It starts uncapped (at a tenth of a core chromium takes longer to start than a run lasts)
      # and is moved into the group, every process of it, once it is ready.
      group=
      if [[ $client == capped ]]; then
        group=$(cpu_group) || { echo "    no cpu cgroup here: skipped"; continue; }
      fi
      "${client_pin[@]}" /usr/bin/python3 tools/bench/scope_page.py "${client/capped/browser}" "http://127.0.0.1:$port/" "$seconds" > "$tmp/page" 2>&1 &
      page=$!
      for ((t = 0; t < 300; t++)); do grep -q "browser ready" "$tmp/page" && break; sleep 0.1; done
      [[ -n $group ]] && move_tree "$page" "$group"
      [[ $client != poll ]] && sleep 2
      run local-realtime.yaml "$rate" cyclonedds "$seconds" --scope "127.0.0.1:$port"
      wait "$page" || true
      grep -v "browser ready" "$tmp/page" | sed 's/^/    /'
    done
  done
  exit 0
fi

echo "== composed-all.yaml (the whole loop, emulator included, in one process; identifier apart)"
"$crest" bench realtime "$deploy/composed-all.yaml" --rates "${composed_rates// /,}" --seconds "$composed_s"
echo "== composed.yaml (encoder, controller, actuator in one process; emulator and identifier apart)"
"$crest" bench realtime "$deploy/composed.yaml" --rates "${composed_rates// /,}" --seconds "$composed_s"
echo "== local-realtime.yaml (five processes)"
"$crest" bench realtime "$deploy/local-realtime.yaml" --rates "${rates// /,}" --buses cyclonedds,fastdds --seconds "$seconds"
