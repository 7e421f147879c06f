method: stepped
# Snapped to whole-sample periods at the deployment's rate (20 kHz: every one of these is exact).
frequencies_hz: [20, 50, 100, 200, 500, 1000]
amplitude_m: 1.0e-7
settle_cycles: 4
measure_cycles: 6
start_s: 0.3
output: identifier_raw.csv
