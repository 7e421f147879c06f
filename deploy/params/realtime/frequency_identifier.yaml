# A stepped sine for the realtime deployments: below the Nyquist frequency of local-realtime.yaml (4 kHz).
method: stepped
frequencies_hz: [10, 20, 50, 100, 200]
amplitude_m: 1.0e-7
settle_cycles: 4
measure_cycles: 4
start_s: 0.25
output: identifier_raw.csv
