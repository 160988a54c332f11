pipeline:
  use_events: false
