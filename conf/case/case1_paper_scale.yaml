# Case 1 at the paper's scale (docs/control.md, "The cases at the paper's scale"): the start and run length where our
# TFO-MPC has the paper's Table 5 RMSE (0.124 m) and ITSE (830), found by `python -m pipelines.paper_scale`
# (outputs/paper_scale/reconstruction.json; the tables stage checks these values against it).
defaults:
  - case1
  - _self_
variant: paper_scale
duration: 11.46              # [s] N = 1146 periods
theta0: [3.421628, 0.039920, -0.079193, -1.781048, 0.566719, 0.161554]   # at rest, EE 0.593 m from the target [rad]
