# Case 2 (paper section 6.4, eq. 35): p_ref(t) = target + axis_a cos(omega t) + axis_b sin(omega t),
# i.e. [0.7 - 0.05 cos(pi t / 20), 0.05 sin(pi t / 20), 0.7 - 0.05 cos(pi t / 20)] m: one lap in 40 s.
id: 2
variant: ''                  # the case itself (a variant writes control/case<id>_<variant>)
reference: circle
target: [0.7, 0.0, 0.7]      # centre [m], world frame
axis_a: [-0.05, 0.0, -0.05]  # [m]
axis_b: [0.0, 0.05, 0.0]     # [m]
omega: 0.15707963267948966   # pi / 20 [rad/s]
duration: 40.0               # one lap [s] (the paper gives none)
theta0: ${sim.theta0}        # start at rest where the data start: EE 0.116 m from p_ref(0) [rad]
