# The stage for the paper's section VI studies: the model the controller was designed on, made as
# imperfect as a real stage (components/plant_emulator/README.md, "Study conditions", says why each value).
plant_from_design: ../../designs/paper_table1.yaml   # eq. (plant) with its 250 us delay
encoder_resolution_m: 1.0e-8                        # Renishaw RLE10: 10 nm counts
initial_position_m: 0.0
sensor_noise_m: 2.0e-9                              # interpolation noise, a fifth of a count (rms)
disturbance: { bias: 0.01, amplitude: 0.005, frequency_hz: 2 }   # cable force and a slow ripple, input units
model_mismatch: { gain_scale: 1.0, mass_scale: 1.05 }            # payload 5 % heavier than the model
resonances: []
seed: 1
