format: twist-sequence/1
duration_ns: 10
radars:
  - {name: a, dims: 2, T_B_S: {q_xyzw: [0, 0, 0, 1], t: [0, 0, 0]}}
generator: {tool: x}
