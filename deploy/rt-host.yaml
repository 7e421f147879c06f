# The stage PC's loop set up for a tuned real-time host (deploy/README.md, "Tuning a real-time
# host"): the whole loop in one process at 20 kHz on the memory bus (as composed-all.yaml; on the
# stage, hardware.yaml's encoder and DAC drivers stand where the emulator is), its rate loop at
# SCHED_FIFO 80 on a core of its own, memory locked, waking 10 us early and spinning to each
# deadline. The identifier, over DDS, runs on the other cores. Pin the loop's process to the
# isolated core with a systemd drop-in (deploy/README.md shows it); crest says at start what the
# host lacks (governor, isolated cores, PREEMPT_RT, priority, memory lock).
name: rt-host
mode: realtime
sample_rate_hz: 20000
certify: { delay: ignore }   # the paper's delay-free certificate (Table I is not certified with its delay)
duration_s: 10
# 5 ticks (250 us) in a row without their command latch the safe drive: a tuned host never
# stalls that long (the development VM's files allow 100).
deadline_periods: 5
latency_budget_samples: 0
domain_id: 16
partition: crest
qos_dir: qos
network: { interface: 127.0.0.1, peers: [127.0.0.1], multicast: false, shared_memory: true }
realtime: { priority: 80, lock_memory: true, spin_us: 10 }
hosts:
  local:
    processes:
      loop:       { bus: cyclonedds, components: [plant_emulator, encoder_acquisition, reset_controller, actuator_output] }
      identifier: { bus: cyclonedds, components: [frequency_identifier] }
components:
  plant_emulator: params/plant_emulator.yaml
  encoder_acquisition: params/encoder_acquisition.yaml
  reset_controller: params/realtime/reset_controller.yaml
  actuator_output: params/realtime/actuator_output.yaml
  frequency_identifier: params/frequency_identifier.yaml
