# The paper's section VI studies (Tables II and III) on a disturbance-dominated stage: the slow
# disturbance ten times that of paper.yaml's stage, the mass known to 1 % (plant_emulator_disturbed.yaml). Run with
#   crest experiment tracking deploy/studies/paper_disturbed.yaml     (--deploy deploy/local.yaml: distributed)
#   crest experiment noise deploy/studies/paper_disturbed.yaml
stage: ../local.yaml                        # encoder, actuator (16-bit DAC) and processes
design: ../designs/paper_table1.yaml
emulator: ../params/studies/plant_emulator_disturbed.yaml
gamma: 0.5
tracking:
  p: [1, 0.75, 0.5, 0.25, 0]
  # A wafer-stage-like scan: 1 mm strokes at 10 mm/s (the paper gives no numbers).
  scan: { amplitude_m: 1.0e-3, velocity_m_s: 0.01, acceleration_m_s2: 0.5, jerk_m_s3: 50, snap_m_s4: 1.0e4, cycles: 2, dwell_s: 0.05 }
  feedforward: { from: plant }
  tail_s: 0.05
noise:
  p: [1, 0]
  freq_hz: [300, 400, 500, 600, 700, 800, 900, 1000]
  amplitude_m: 2.0e-6
  settle_s: 0.5
  duration_s: 5
  grid_hz: 10
