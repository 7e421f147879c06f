device: sim             # counts from the plant emulator over the bus
resolution_m: 1.0e-8    # 10 nm per count
offset_m: 0.0
direction: 1
