# The cases at the paper's scale (ffsr/scale.py, docs/control.md "The cases at the paper's scale"): the start and the
# run length that the proposed method's RMSE and ITSE in Tables 5-6 imply, our TFO-MPC's error curve assumed.
cases: [1, 2]
controller: tfo_mpc
grid: [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]   # starts theta_f + s (theta0 - theta_f) tried [-]
max_duration: 60.0      # [s] each start's run
iterations: 8           # bisection steps in the bracket [-]
tolerance: 0.01         # [m] a usable start ends within LOST_FACTOR of this and never strays after reaching it
