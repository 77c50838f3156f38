# The worked example of the bogie-frame frequency-matching paper: the first frame mode
# (test, PolyMAX) before wheel reprofiling at tare (AW0) and crush load (AW3), wheel
# polygon orders 1–5, 100–120 km/h (the traction motor's characteristic speed interval),
# semi-worn wheel 0.84 m. Eq. 11 is the paper's basis; Eq. 10 is the check its order-3
# sentence actually uses; Eq. 14 is the transmissibility band.
title: Bogie frame vs wheel polygon (paper example)
speed_kmh: {start: 100, stop: 120, step: 1}
diameter_m: 0.84
excitations:
  - kind: wheel_polygon
    orders: "1-5"
components:
  - name: bogie frame
    criteria: [eq10, eq11, eq14]
    conditions:
      - name: AW0
        modes: [{frequency_hz: 43.829, label: frame torsion}]
      - name: AW3
        modes: [{frequency_hz: 46.158, label: frame torsion}]
