# Case 2 at the paper's scale (docs/control.md, "The cases at the paper's scale"). No start of the ray gives our TFO-MPC
# the paper's Table 6 RMSE (0.0284 m) and ITSE (370) while it stays on the circle, so the variant takes case 1's factor
# along the ray (s = 2.8164) over one lap (`python -m pipelines.paper_scale`: reconstruction.json's fallback; the
# tables stage checks these values against it).
defaults:
  - case2
  - _self_
variant: paper_scale
duration: 40.0               # [s] one lap
theta0: [2.931500, 1.125566, 0.887152, -2.669268, 1.032957, 0.252232]    # at rest, EE 0.422 m from p_ref(0) [rad]
