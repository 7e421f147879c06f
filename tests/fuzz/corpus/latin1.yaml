design:
  crossover_hz: 100 # 100 µm
