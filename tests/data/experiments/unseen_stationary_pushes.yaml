armd_config: 1
run:
  max_duration_s: 56
sim:
  external_force:
    pushes:
      - {start_s: 10.5, direction: [0, 0, -1], peak_n: 12, rise_s: 0.2, hold_s: 3.0}
      - {start_s: 15.2, direction: [1, -1, 0], peak_n: 18, rise_s: 0.5, hold_s: 1.0}
      - {start_s: 19.0, direction: [0, 1, 1], peak_n: 8, rise_s: 0.2, hold_s: 4.0}
      - {start_s: 26.0, direction: [-1, 0, 1], peak_n: 35, rise_s: 0.4, hold_s: 1.5}
      - {start_s: 31.0, direction: [1, 0, 0], peak_n: 5, rise_s: 0.3, hold_s: 6.0}
      - {start_s: 40.0, direction: [-1, -1, -1], peak_n: 22, rise_s: 0.25, hold_s: 2.5}
      - {start_s: 46.0, direction: [0, 1, 0], peak_n: 15, rise_s: 1.0, hold_s: 3.0}
