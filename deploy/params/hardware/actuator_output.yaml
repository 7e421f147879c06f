# Template: the stage's amplifier input, from your driver library (components/actuator_output/README.md).
driver:
  library: /opt/lab/lib/libstage_io.so
  name: stage_dac
  options: {}
limit: 10.0             # |command| <= limit, input units (the amplifier's rated input)
slew_per_s: 1.0e6       # input units per second
dac_bits: 16            # quantisation 2 dac_range / 2^dac_bits
dac_range: 10.0
safe_value: 0.0         # what the stage gets on stop, on a missing command and at start
watchdog_periods: 10    # realtime: safe value after this many periods without a command
