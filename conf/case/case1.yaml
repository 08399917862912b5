# Case 1 (paper section 6.3): a fixed EE target, 20 % heavier plant, joint disturbance (conf/plant/uncertain).
id: 1
variant: ''                  # the case itself (a variant writes control/case<id>_<variant>)
reference: fixed
target: [0.5, 0.0, 0.5]      # p_ref [m], world frame
axis_a: [0.0, 0.0, 0.0]      # [m] (unused by a fixed target)
axis_b: [0.0, 0.0, 0.0]      # [m]
omega: 0.0                   # [rad/s]
duration: 20.0               # [s] (the paper gives none)
theta0: ${sim.theta0}        # start at rest where the data start: EE 0.17 m from the target [rad]
