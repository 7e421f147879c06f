# The stage itself: no plant emulator. encoder_acquisition and actuator_output select a hardware
# device backend (see their READMEs for the driver interface); everything else is as in local.yaml.
# crest ships only the sim device: replace "sim" below with your driver's name once it is built in.
name: hardware
mode: realtime
sample_rate_hz: 20000
duration_s: 10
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
  encoder_acquisition: params/encoder_acquisition.yaml
  reset_controller: params/reset_controller.yaml
  actuator_output: params/actuator_output.yaml
  frequency_identifier: params/frequency_identifier.yaml
