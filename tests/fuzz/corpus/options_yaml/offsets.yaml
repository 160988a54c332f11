smoother:
  estimate_time_offsets: true
