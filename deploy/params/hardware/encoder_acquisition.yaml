# Template: the stage's own encoder. "my_encoder" is the name your driver registers with
# RegisterEncoderDevice (components/encoder_acquisition/README.md); until a driver by that name is
# built into the process, crest refuses this file and lists the devices it has.
device: my_encoder
resolution_m: 1.0e-8    # 10 nm per count (the paper's Renishaw RLE10)
offset_m: 0.0           # subtracted after scaling
direction: 1            # -1 when the encoder counts against the actuator's positive force
