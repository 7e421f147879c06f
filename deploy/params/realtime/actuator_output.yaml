# The actuator for wall-clock deployments: as params/actuator_output.yaml, with a watchdog that
# tolerates the DDS tails of an ordinary Linux host (milliseconds) but not a dead controller.
device: sim
limit: 10.0
slew_per_s: 1.0e9
dac_bits: 16
dac_range: 10.0
safe_value: 0.0
watchdog_periods: 1000    # 50 ms at 20 kHz, 250 ms at 4 kHz without a command -> safe value
