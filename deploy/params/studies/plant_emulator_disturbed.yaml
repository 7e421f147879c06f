# The study stage with a ten times larger slow disturbance and a well-identified mass: a stage whose
# tracking error is disturbance-dominated (components/plant_emulator/README.md, "Study conditions").
plant_from_design: ../../designs/paper_table1.yaml
encoder_resolution_m: 1.0e-8
initial_position_m: 0.0
sensor_noise_m: 2.0e-9
disturbance: { bias: 0.01, amplitude: 0.05, frequency_hz: 2 }
model_mismatch: { gain_scale: 1.0, mass_scale: 1.01 }
resonances: []
seed: 1
