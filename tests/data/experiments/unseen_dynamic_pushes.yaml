armd_config: 1
sim:
  external_force:
    pushes:
      - {start_s: 8.0, direction: [0, 0, 1], peak_n: 15, rise_s: 0.2, hold_s: 2.5}
      - {start_s: 12.3, direction: [1, 1, 0], peak_n: 25, rise_s: 0.4, hold_s: 1.5}
      - {start_s: 16.2, direction: [-1, 0, 0], peak_n: 12, rise_s: 0.2, hold_s: 1.0}
      - {start_s: 20.0, direction: [0, -1, 1], peak_n: 20, rise_s: 0.3, hold_s: 3.0}
      - {start_s: 26.3, direction: [0, 0, -1], peak_n: 18, rise_s: 0.25, hold_s: 2.0}
      - {start_s: 31.0, direction: [1, 0, -1], peak_n: 30, rise_s: 0.5, hold_s: 2.0}
      - {start_s: 36.2, direction: [0, 1, 0], peak_n: 10, rise_s: 0.2, hold_s: 4.0}
      - {start_s: 42.5, direction: [-1, 1, 1], peak_n: 16, rise_s: 0.3, hold_s: 2.0}
