# Two hosts: the stage PC runs the loop (plant emulator, or the stage's drivers, encoder, controller,
# actuator) and the analysis PC the identifier. Discovery by configured peers (unicast), so it works
# without multicast and across routers: put your two hosts' addresses in network.peers and in each
# host's interface, then run on each host
#   crest launch deploy/lab-two-hosts.yaml --host stage       (this one records the loop)
#   crest launch deploy/lab-two-hosts.yaml --host analysis
# Lockstep here, with the whole loop on the stage PC (tests/system/deployments_test.cpp runs it
# across two network namespaces); in wall-clock time with the controller on the analysis PC, the
# loop across the link: lab-two-hosts-realtime.yaml.
name: lab-two-hosts
mode: lockstep
sample_rate_hz: 20000
certify: { delay: ignore }   # the paper's delay-free certificate (Table I is not certified with its delay)
duration_s: 1.2
domain_id: 14
partition: crest
qos_dir: qos
network: { peers: [192.168.10.10, 192.168.10.20], multicast: false, shared_memory: false }
hosts:
  stage:
    network: { interface: 192.168.10.10 }
    processes:
      emulator:   { bus: cyclonedds, components: [plant_emulator] }
      encoder:    { bus: cyclonedds, components: [encoder_acquisition] }
      controller: { bus: cyclonedds, components: [reset_controller] }
      actuator:   { bus: cyclonedds, components: [actuator_output] }
  analysis:
    network: { interface: 192.168.10.20 }
    processes:
      identifier: { bus: cyclonedds, components: [frequency_identifier] }
components:
  plant_emulator: params/plant_emulator.yaml
  encoder_acquisition: params/encoder_acquisition.yaml
  reset_controller: params/reset_controller.yaml
  actuator_output: params/actuator_output.yaml
  frequency_identifier: params/frequency_identifier.yaml
