# The paper's Table I controller, designed, discretised and certified at start-up from its design
# config (controller: { file: controller.json } loads a file made by crest design instead).
controller: { design: ../designs/paper_table1.yaml }
# A short tracking burst: two periods of a 1 um, 10 Hz sine, then rest for the identification.
reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }
excitation_from_identifier: true
loop_signals_block: 100
allow_uncertified: false
