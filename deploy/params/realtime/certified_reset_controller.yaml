# The controller of deploy/local-realtime.yaml: a lag reset design made for that loop (4 kHz, two
# samples of latency budget, the stage's 250 us: 750 us of delay in all) and certified with its
# delay exactly (deploy/designs/realtime_4khz.yaml says how it was chosen). Designed and certified at
# start-up at the deployment's rate and budget, so crest launch --rate-hz and crest bench realtime
# redesign it for each rate they run.
controller: { design: ../../designs/realtime_4khz.yaml, at_deployment_rate: true }
reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }
excitation_from_identifier: true
loop_signals_block: 100
allow_uncertified: false
