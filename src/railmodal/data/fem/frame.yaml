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

# Grounded springs, distributed over the seat area (total stiffness of the seat).
# The air springs stiffen with the carbody load: one triple per load condition.
springs:
  - {name: primary FL, select: {surface: primary_spring_fl}, stiffness_n_per_m: [8.0e6, 4.0e6, 1.2e6]}
  - {name: primary FR, select: {surface: primary_spring_fr}, stiffness_n_per_m: [8.0e6, 4.0e6, 1.2e6]}
  - {name: primary RL, select: {surface: primary_spring_rl}, stiffness_n_per_m: [8.0e6, 4.0e6, 1.2e6]}
  - {name: primary RR, select: {surface: primary_spring_rr}, stiffness_n_per_m: [8.0e6, 4.0e6, 1.2e6]}
  - name: air spring left
    select: {surface: air_spring_left}
    stiffness_by_load_n_per_m: {AW0: [1.2e5, 1.2e5, 2.6e5], AW3: [1.8e5, 1.8e5, 4.4e5]}
  - name: air spring right
    select: {surface: air_spring_right}
    stiffness_by_load_n_per_m: {AW0: [1.2e5, 1.2e5, 2.6e5], AW3: [1.8e5, 1.8e5, 4.4e5]}

# Lumped masses with rotary inertia about their own centre (global axes), coupled to
# their mount surface by kinematic averaging (RBE3 kind: no added stiffness).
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
