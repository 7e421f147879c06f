# The Table I controller for wall-clock deployments: designed and certified at start-up, and
# discretised at the deployment's rate (local-realtime.yaml runs below the design's 20 kHz).
controller: { design: ../../designs/paper_table1.yaml, at_deployment_rate: true }
reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }
excitation_from_identifier: true
loop_signals_block: 100
allow_uncertified: false
