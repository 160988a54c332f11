smoother:
  tightly_coupled: true
