# Template for the stage itself: no plant emulator. encoder_acquisition and actuator_output take
# their devices from a driver library named in params/hardware/*.yaml. Step by step:
#   1. install crest (cmake --install build --prefix /opt/crest);
#   2. write the encoder and DAC devices and register them (components/encoder_acquisition/README.md
#      and components/actuator_output/README.md; tests/package/driver/ is a complete example);
#   3. build the library against the installed crest (find_package(crest), crest::devices);
#   4. put its path and device names in params/hardware/*.yaml;
#   5. crest launch deploy/hardware.yaml: the encoder's sample clock drives the loop. A DAC updated
#      on that same clock (ActuatorDevice::Clocked) applies command k at tick k + D
#      (latency_budget_samples, 2 by default in realtime), holds on a miss and goes safe after
#      deadline_periods misses in a row, every tick in the run's dac_record.csv; a DAC without a
#      clock writes each command as it arrives.
# As shipped, /opt/lab/lib/libstage_io.so does not exist and this file is refused before anything
# starts, naming it. deploy/README.md has more.
name: hardware
mode: realtime
sample_rate_hz: 20000
certify: { delay: ignore }   # the paper's delay-free certificate (Table I is not certified with its delay)
duration_s: 10
# The loop's threads, the driver's own among them (made through ctx.realtime_threads()), at
# SCHED_FIFO 80 and the middleware's at 79, memory locked: as root or with LimitRTPRIO and
# LimitMEMLOCK (deploy/systemd/). Where not permitted, crest launch warns and the loop runs at normal
# priority, where a busy host trips the 10-period watchdog (0.5 ms here). crest bench realtime
# deploy/hardware.yaml says what watchdog and budget this host needs (deploy/README.md).
realtime: { priority: 80, lock_memory: true }
domain_id: 10
partition: crest
qos_dir: qos
network: { interface: 127.0.0.1, peers: [127.0.0.1], multicast: false, shared_memory: true }
hosts:
  stage:
    processes:
      loop:       { bus: cyclonedds, components: [encoder_acquisition, reset_controller, actuator_output] }
      identifier: { bus: cyclonedds, components: [frequency_identifier] }
components:
  encoder_acquisition: params/hardware/encoder_acquisition.yaml
  reset_controller: params/reset_controller.yaml
  actuator_output: params/hardware/actuator_output.yaml
  frequency_identifier: params/frequency_identifier.yaml
