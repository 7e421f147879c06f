device: sim             # drive command to the plant emulator over the bus
limit: 10.0             # input units
slew_per_s: 1.0e6
dac_bits: 16
dac_range: 10.0
safe_value: 0.0
watchdog_periods: 10
