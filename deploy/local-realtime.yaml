# All five components as separate processes on this host, in wall-clock time (realtime mode) at a
# rate this host holds: 4 kHz. Each sample crosses four DDS hops (counts, position, effort, drive);
# on this 2-core VM their round trip has a median near 0.2 ms and a p99 near 0.6 ms, so 20 kHz
# (0.05 ms) cannot close the loop in a period across processes: see deploy/README.md, "Realtime".
name: local-realtime
mode: realtime
sample_rate_hz: 4000
duration_s: 2
# The stage's watchdog: 800 ticks (200 ms) in a row without their command latch its safe drive.
# Sized as crest bench realtime sizes it, twice the longest stall measured: beside a parallel build
# on this 2-core VM the rate loop at SCHED_FIFO 80 was once woken 102 ms late (100 ticks, 25 ms,
# tripped 2 runs of 50 there); the actuator's own watchdog is 1000 periods (250 ms). A real stage
# on a tuned host needs far less (deploy/hardware.yaml: 10 periods).
deadline_periods: 800
# The command computed from sample k drives the stage at tick k + 2: 0.75 ms from the counts to the
# tick, beyond the four hops' p99 here (0.6 ms); about one tick in 500 misses (it holds the value
# before). The controller is designed and certified for the plant's 250 us plus these 0.5 ms
# (params/realtime/certified_reset_controller.yaml); crest bench realtime says what budget and
# watchdog this host needs (deploy/README.md, "Sizing the watchdog").
latency_budget_samples: 2
domain_id: 12
partition: crest
qos_dir: qos
network: { interface: 127.0.0.1, peers: [127.0.0.1], multicast: false, shared_memory: true }
# The loop's threads at SCHED_FIFO 80, the middleware's at 79: above a build or a browser on the same
# host. Where that is not permitted (not root, no CAP_SYS_NICE or rtprio limit), crest launch warns
# and the loop runs at normal priority.
realtime: { priority: 80, lock_memory: false }
hosts:
  local:
    processes:
      emulator:   { bus: cyclonedds, components: [plant_emulator] }
      encoder:    { bus: cyclonedds, components: [encoder_acquisition] }
      controller: { bus: cyclonedds, components: [reset_controller] }
      actuator:   { bus: cyclonedds, components: [actuator_output] }
      identifier: { bus: cyclonedds, components: [frequency_identifier] }
components:
  plant_emulator: params/plant_emulator.yaml
  encoder_acquisition: params/encoder_acquisition.yaml
  reset_controller: params/realtime/certified_reset_controller.yaml
  actuator_output: params/realtime/actuator_output.yaml
  frequency_identifier: params/realtime/frequency_identifier.yaml
