# The paper's identified Lorentz stage (eq. plant) with its 250 us delay, taken from the design
# config so that the model exists once. Encoder: Renishaw RLE10, 10 nm. No noise, no disturbance:
# the reference conditions; studies switch them on (see components/plant_emulator/README.md).
plant_from_design: ../designs/paper_table1.yaml
encoder_resolution_m: 1.0e-8
initial_position_m: 0.0
sensor_noise_m: 0.0
disturbance: { bias: 0.0, amplitude: 0.0, frequency_hz: 0.0 }
resonances: []
seed: 1
