# A CRONE-1 lag reset design for the wall-clock loop of deploy/local-realtime.yaml: 4 kHz, two
# samples of latency budget, the paper's stage with its 250 us delay (750 us in all). Table I's
# 100 Hz crossover is out of reach there with the delay designed in (nu* = 1.04 at 45 deg), and
# Table I itself runs at 21.5 deg of phase margin as it runs and is not certified with its delay.
# This one halves the crossover and the corners, designs for the whole delay, and is certified with
# it exactly (frequency-domain H_beta; gamma = 0.5 certifies from p = 0.753, crest stability
# --range): as it runs, 44.64 deg of phase margin at 50 Hz and 11.2 dB of gain margin (crest design).
plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }
design:
  phase_margin_deg: 50
  crossover_hz: 50
  lead_corner_hz: 6.25
  lag_corner_hz: 400
  integrator_corner_hz: 4.17
  lowpass_corner_hz: 600
  integrator_order: 1
  lowpass_order: 1
  oustaloup_cells: 4
  include_delay_in_design: true
  c0_gain: describing_function
reset: { strategy: lag, gamma: 0.5, p: 0.8 }
sample_rate_hz: 4000
latency_budget_samples: 2
