# Template for the stage itself: no plant emulator. encoder_acquisition and actuator_output name
# hardware device backends in params/hardware/ (my_encoder, my_dac); crest ships only the sim
# device, so as shipped this file is refused, naming the unknown device and the known ones. Build
# your driver in (components/encoder_acquisition/README.md, components/actuator_output/README.md),
# put its name in params/hardware/*.yaml, and this is the deployment. deploy/README.md has more.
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
  encoder_acquisition: params/hardware/encoder_acquisition.yaml
  reset_controller: params/reset_controller.yaml
  actuator_output: params/hardware/actuator_output.yaml
  frequency_identifier: params/frequency_identifier.yaml
