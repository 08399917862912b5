# @package sim
# The paper's control cases: the default plant with 20 % mass and inertia uncertainty (read as a true
# robot 20 % heavier than the controllers' nominal model) and the joint disturbance Delta_m(t).
defaults:
  - default
  - _self_
mismatch:
  mass_scale: 1.2        # [-]
  inertia_scale: 1.2     # [-]
disturbance:
  enabled: true
