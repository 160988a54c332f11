smoother:
  loss: none
