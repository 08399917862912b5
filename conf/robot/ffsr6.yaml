# Table 2 of the paper: the 6-DOF micro-nano free-floating space robot (UR5-like arm on a 40 kg base).
# Units: kg, kg m^2, m, rad. Inertias are about each body's CM, in that body's frame, ordered
# [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]. See docs/robot.md for how the table is read.
name: ffsr6
base:
  mass: 40.0
  inertia: [1.5, 1.0, 1.2, 0.0, 0.0, 0.0]
  mount: [0.15, 0.0, 0.29]          # b0: joint 1 position from the base CM, base frame [m]
links:
  mass: [3.7, 8.393, 2.275, 1.219, 1.219, 2.1879]
  inertia:
    - [0.0067, 0.0064, 0.0067, 0.0, 0.0, 0.0]
    - [0.0149, 0.3564, 0.3553, 0.0, 0.0, 0.0]
    - [0.0025, 0.0551, 0.0546, 0.0, 0.0034, 0.0]
    - [0.0012, 0.0012, 0.0009, 0.0, 0.0, 0.0]
    - [0.0012, 0.0012, 0.0009, 0.0, 0.0, 0.0]
    - [0.04, 0.04, 0.01, 0.0, 0.0, 0.0]
  com:                              # b_i: CM of link i in its standard-DH frame i [m]
    - [0.0, -0.02561, 0.00193]
    - [0.2125, 0.0, 0.11336]
    - [0.11993, 0.0, 0.0265]
    - [0.0, -0.0018, 0.01634]
    - [0.0, 0.0018, 0.01634]
    - [0.0, 0.0, -0.11159]
dh:                                 # standard Denavit-Hartenberg, joint i rotates about z_(i-1)
  d: [0.089159, 0.0, 0.0, 0.093, 0.09465, 0.2423]
  alpha: [1.5707963267948966, 0.0, 0.0, 1.5707963267948966, -1.5707963267948966, 0.0]
  a: [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
  theta_offset: [0.0, -1.5707963267948966, 1.5707963267948966, 3.141592653589793, -1.5707963267948966, 0.0]
