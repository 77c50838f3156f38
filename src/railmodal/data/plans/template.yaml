# railmodal frequency plan — printed by `railmodal plan template`.
# Run it with:  railmodal plan plan.yaml [--json out.json] [--csv out.csv] [--chart out.png]
# Units are in the key names (km/h, m, Hz); damping ratios and factors are fractions.
title: Subway bogie frame against wheel polygons (example values of the paper)

# Running speeds: one number, a list, or a grid {start, stop, step} / {start, stop, count}.
speed_kmh: {start: 100, stop: 120, step: 1}

# Wheel rolling diameters: the paper used one semi-worn 0.84 m; new to fully worn, e.g.
# {start: 0.77, stop: 0.84, count: 5}.
diameter_m: 0.84

# Your own criteria (optional). Built in: eq9 (0.7/1.414, first mode only), eq10 (0.7/1.414,
# every mode), eq11 (0.85/1.15) and eq14 (band from Eq. 13 with ζ 0.1 % / 5 % and a 3 %
# threshold: 0.8267–1.1975).
criteria:
  eq14_tight:            # Eq. 13 band with other damping bounds
    kind: transmissibility
    damping_low: 0.001
    damping_high: 0.05
    threshold: 0.03
  keep_10_percent:       # any band: violated when lower_factor ≤ f/f_n ≤ upper_factor
    kind: band
    lower_factor: 0.9
    upper_factor: 1.1
    modes: all           # or "first": only the lowest mode

# Excitation catalogue. kinds: wheel_polygon, wheel_rotation, motor_rotation (gear_ratio),
# gear_mesh (gear_ratio, pinion_teeth), rail_corrugation (wavelength_m),
# sleeper_passing (spacing_m), fixed (frequency_hz). orders: "1-20", "1,3,5" or [1, 2].
excitations:
  - kind: wheel_polygon      # Eq. 15: f = v·r / (3.6·π·D)
    orders: "1-5"
  - kind: sleeper_passing
    spacing_m: 0.6
    orders: [1]
  # - kind: gear_mesh        # replace with your drive's values
  #   gear_ratio: 6.3
  #   pinion_teeth: 16
  #   orders: [1, 2]
  # - kind: rail_corrugation
  #   wavelength_m: 0.08
  # - kind: fixed
  #   name: converter
  #   frequency_hz: 300

# Components: criteria that apply, and modes per load condition, listed or read from a
# mode-set JSON file (written by `railmodal oma`/`railmodal fem`; relative to this file).
components:
  - name: bogie frame
    criteria: [eq10, eq11, eq14]
    conditions:
      - name: AW0
        modes:
          - {frequency_hz: 43.829, label: frame torsion}
      - name: AW3
        modes:
          - {frequency_hz: 46.158, label: frame torsion}
      # - name: FE constrained
      #   modes_file: frame_fe.json
      #   frequency_range_hz: [1, 200]   # drop rigid-body modes
      #   max_modes: 5                   # the paper looks at the first 3–5 modes
