# Two hosts in wall-clock time, the loop across the link: the stage PC runs the stage (plant
# emulator, or the stage's drivers, with encoder and actuator), the analysis PC the reset controller
# and the identifier. Put your hosts' addresses in network.peers and each host's interface (or
# one subnet, interface: 192.168.10.0/24, for both), export the same CREST_RUN_ID on both, then
#   crest launch deploy/lab-two-hosts-realtime.yaml --host stage --record loop.csv
#   crest launch deploy/lab-two-hosts-realtime.yaml --host analysis
# At 4 kHz with D = 4 samples of latency budget (the link's two hops and the controller's step:
# `crest bench transport --peer` measures a hop); the stage's watchdog latches its safe drive after
# deadline_periods (100) ticks without a command. tests/system/deployments_test.cpp runs this file
# across two network namespaces (TwoHosts.CuttingTheLinkUnderARemoteController...).
name: lab-two-hosts-realtime
mode: realtime
sample_rate_hz: 4000
deadline_periods: 100
latency_budget_samples: 4
certify: { delay: ignore }   # the paper's delay-free certificate (Table I is not certified with its delay)
duration_s: 1.2
domain_id: 15
partition: crest
qos_dir: qos
network: { peers: [192.168.10.10, 192.168.10.20], multicast: false, shared_memory: false }
hosts:
  stage:
    network: { interface: 192.168.10.10 }
    processes:
      emulator:   { bus: cyclonedds, components: [plant_emulator] }
      encoder:    { bus: cyclonedds, components: [encoder_acquisition] }
      actuator:   { bus: cyclonedds, components: [actuator_output] }
  analysis:
    network: { interface: 192.168.10.20 }
    processes:
      controller: { bus: cyclonedds, components: [reset_controller] }
      identifier: { bus: cyclonedds, components: [frequency_identifier] }
components:
  plant_emulator: params/plant_emulator.yaml
  encoder_acquisition: params/encoder_acquisition.yaml
  reset_controller: params/realtime/reset_controller.yaml
  actuator_output: params/realtime/actuator_output.yaml
  frequency_identifier: params/realtime/frequency_identifier.yaml
