pipeline:
  use_radar: false
