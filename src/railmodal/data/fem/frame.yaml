# railmodal FE modal configuration: the built-in bogie frame, free and in service.
# Units are SI and named in the keys (m, kg, N/m, Pa, Hz). Axes: x longitudinal,
# y lateral (left = +y), z vertical up; origin at the frame centre.

# Geometry: either a mesh file (Abaqus/CalculiX .inp, Nastran .bdf, gmsh .msh, VTK) with
# tet4/tet10/hex8/hex20 elements...
#   mesh: frame.inp
# ...or the built-in parametric frame (all parameters optional; see `railmodal fem frame`).
frame:
  side_beam_length_m: 2.9
  side_beam_spacing_m: 2.0
  side_beam_wall_m: 0.016
  cross_beam_spacing_m: 0.7
  mesh_size_m: 0.11          # target element size
  joint_mesh_size_m: 0.055   # near the cross-beam / side-beam joints
  element_order: 2           # quadratic tetrahedra (recommended for thin walls)

material: {youngs_modulus_pa: 2.06e11, poisson_ratio: 0.3, density_kg_m3: 7850}

# Fixed DOFs on a selection: {surface: NAME}, {node_set: NAME} or
# {box: [[x0, y0, z0], [x1, y1, z1]]}. None here: the frame rests on its springs.
supports: []

# The suspension, from physics (railmodal.fem.suspension): each element is a grounded
# spring distributed over its seat whose stiffness follows from the load it carries.
# Every constant below is ASSUMED (typical of a B-type metro motor car; no value is given
# by the paper, whose Table of design values is not in its text) unless a source is named.
vehicle_load:
  carbody_tare_mass_kg: 26000   # assumed: motor-car carbody without bogies
  passenger_mass_kg: 60         # 60 kg per passenger, the Chinese metro convention (GB/T 7928)
  # AW0 tare; AW1 seated (36 seats, assumed); AW2 + 6 standing/m²; AW3 + 9 standing/m²
  # (the GB/T 7928 densities) on 35 m² of standing floor (assumed)
  passengers: {AW0: 0, AW1: 36, AW2: 246, AW3: 351}
  bogies_per_car: 2
  evaluation_frequency_hz: 45   # stiffness evaluated near the paper's first mode (43.8-46.2 Hz)

suspension:
  # air springs: pressure = carbody share / effective area; vertical stiffness of the
  # bellows alone at frame frequencies (the reservoir is cut off above 1/(2 pi tau) = 3 Hz)
  - name: air spring left
    select: {surface: air_spring_left}
    air_spring: &air
      effective_area_m2: 0.2          # assumed (effective diameter 0.50 m)
      effective_area_slope_m: 0.05    # assumed dA/dz, area grows on compression
      bag_volume_m3: 0.055            # assumed
      reservoir_volume_m3: 0.08       # assumed auxiliary reservoir
      polytropic_exponent: 1.4        # adiabatic: no heat exchange at tens of Hz
      orifice_time_constant_s: 0.05   # assumed linearised orifice/pipe
      lateral_stiffness_per_pa_m: 0.4 # assumed: 0.13 MN/m at AW0's 0.32 MPa
  - name: air spring right
    select: {surface: air_spring_right}
    air_spring: *air
  # primary springs: progressive conical rubber springs carrying the carbody share plus
  # the bogie's sprung mass; their shear stiffness is that of the axle-box rubber joint
  - name: primary FL
    select: {surface: primary_spring_fl}
    rubber: &rubber
      initial_stiffness_n_per_m: [5.0e6, 2.5e6, 0.6e6]  # assumed, at zero preload
      limit_deflection_m: 0.15        # assumed hardening limit (45 mm static at AW0)
      shear_exponent: 0.5             # assumed: shear stiffens as the square root of axial
      dynamic_ratio: 1.3              # assumed dynamic/static ratio of filled rubber
  - name: primary FR
    select: {surface: primary_spring_fr}
    rubber: *rubber
  - name: primary RL
    select: {surface: primary_spring_rl}
    rubber: *rubber
  - name: primary RR
    select: {surface: primary_spring_rr}
    rubber: *rubber

# Lumped masses with rotary inertia about their own centre (global axes) on their mount
# surface. attachment: springs (default, the paper's way: a rigid body on stiff springs to
# the seat; link_stiffness_n_per_m: [kx, ky, kz], default 1e10 N/m, ASSUMED - the paper
# says only "a relatively large stiffness value"), rbe2 (the seat follows the body
# rigidly) or rbe3 (kinematic averaging, no added stiffness).
masses:
  - {name: motor front, mass_kg: 600, inertia_kg_m2: [18, 30, 30], position_m: [0.85, 0.35, 0.0],
     attach: {surface: motor_mount_front}}
  - {name: motor rear, mass_kg: 600, inertia_kg_m2: [18, 30, 30], position_m: [-0.85, -0.35, 0.0],
     attach: {surface: motor_mount_rear}}
  - {name: gearbox front, mass_kg: 180, inertia_kg_m2: [6, 8, 6], position_m: [0.75, -0.45, -0.1],
     attach: {surface: gearbox_mount_front}}
  - {name: gearbox rear, mass_kg: 180, inertia_kg_m2: [6, 8, 6], position_m: [-0.75, 0.45, -0.1],
     attach: {surface: gearbox_mount_rear}}

# Sensor points (nearest mesh node); mode shapes are given at "NAME.direction".
sensors:
  - {name: S01, position_m: [1.3, 1.0, 0.16], directions: [y, z]}
  - {name: S02, position_m: [0.8, 1.0, 0.16], directions: [y, z]}
  - {name: S03, position_m: [0.3, 1.0, 0.16], directions: [y, z]}
  - {name: S04, position_m: [-0.3, 1.0, 0.16], directions: [y, z]}
  - {name: S05, position_m: [-0.8, 1.0, 0.16], directions: [y, z]}
  - {name: S06, position_m: [-1.3, 1.0, 0.16], directions: [y, z]}
  - {name: S07, position_m: [1.3, -1.0, 0.16], directions: [y, z]}
  - {name: S08, position_m: [0.8, -1.0, 0.16], directions: [y, z]}
  - {name: S09, position_m: [0.3, -1.0, 0.16], directions: [y, z]}
  - {name: S10, position_m: [-0.3, -1.0, 0.16], directions: [y, z]}
  - {name: S11, position_m: [-0.8, -1.0, 0.16], directions: [y, z]}
  - {name: S12, position_m: [-1.3, -1.0, 0.16], directions: [y, z]}
  - {name: S13, position_m: [0.35, 0.0, 0.1], directions: [y, z]}
  - {name: S14, position_m: [0.35, 0.35, 0.1], directions: [y, z]}
  - {name: S15, position_m: [0.63, 0.45, 0.0], directions: [y, z]}
  - {name: S16, position_m: [-0.63, -0.45, 0.0], directions: [y, z]}

n_modes: 10                  # elastic modes wanted (or band_hz: [f_lo, f_hi])
solver: {factorization: auto}   # auto | cholmod | pardiso | scipy; threads: N
