format: twist-sequence/1
duration_ns: 300000000
seed: 3
scene: room
profile: flip
camera:
  width: 346
  height: 260
  fx: 225.16660498395407
  fy: 225.16660498395407
  cx: 172.5
  cy: 129.5
  distortion:
    model: none
    coeffs: []
  T_B_S:
    q_xyzw: [0.5, -0.5, 0.5, -0.5]
    t: [-0.029999999999999999, 0, 0.040000000000000001]
  time_offset_ns: 0
radars:
  - name: front
    dims: 3
    T_B_S:
      q_xyzw: [0, 0, 0, 1]
      t: [0, 0, 0]
    time_offset_ns: 0
    noise:
      range: 0.14999999999999999
      azimuth: 0.0052359877559829881
      elevation: 0.0087266462599716477
      doppler: 0.050000000000000003
imu:
  T_B_S:
    q_xyzw: [0, 0, 0, 1]
    t: [0, 0, 0]
  rate_hz: 200
  gyro_noise: 0.00033940000000000001
  acc_noise: 0.0040000000000000001
  gyro_bias_rw: 3.8785000000000002e-05
  acc_bias_rw: 0.0060000000000000001
