# Template: the stage's own encoder, from your driver library (components/encoder_acquisition/README.md,
# "Adding a hardware driver"). Until /opt/lab/lib/libstage_io.so exists and registers stage_encoder,
# crest refuses this file before anything starts, naming the library. The options are your driver's.
driver:
  library: /opt/lab/lib/libstage_io.so
  name: stage_encoder
  options: {}
resolution_m: 1.0e-8    # 10 nm per count (the paper's Renishaw RLE10)
offset_m: 0.0           # subtracted after scaling
direction: 1            # -1 when the encoder counts against the actuator's positive force
