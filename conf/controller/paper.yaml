# The controllers' hyperparameters of paper section 6.1 (eqs. 22-33); docs/control.md. Selected through
# conf/controller/{all,tfo_mpc,dk_mpc,dk_fosmc,exp_ctfosmc}.yaml, which set `methods`.
methods: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
den_layers: 3            # models/den_l3 [-]
dkn_d: 30                # models/dkn_d30 [-]
kp: 1.0                  # k_p of eq. 22 [1/s]
horizon: 9               # N_p [steps]
alpha: 0.5               # D^(alpha - 1) = a fractional integral of order 0.5 [-]
lam: 0.6                 # lambda of [e]^lambda [-]
xi: [5, 5, 5, 5, 5, 5, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]               # diag(5 I6, 0.05 I6) [-]
Qz: [20, 20, 20, 20, 20, 20, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]               # diag(20 I6, 0.2 I6) [-]
terminal_scale: 10.0     # Q_N = 10 Q_z [-]
R: [0.001, 0.001, 0.001, 0.01, 0.01, 0.1]                               # diag(0.001 I3, 0.01 I2, 0.1) [-]
K: [200, 200, 200, 200, 200, 200, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]          # DK-FOSMC, diag(200 I6, 0.2 I6) [-]
Kv: [20000, 20000, 20000, 20000, 20000, 20000, 20, 20, 20, 20, 20, 20]   # Exp-CTFOSMC, diag(20000 I6, 20 I6) [-]
gl_memory: 500           # L of eq. 9: 5 s of errors at dt = 10 ms [steps]
fractional_horizon: frozen   # frozen | fixed_point (TFO-MPC, docs/control.md)
fixed_point_iterations: 2    # QP solves per step when fixed_point [-]
qp_solver: osqp          # osqp | daqp
osqp_eps: 1.0e-8         # OSQP eps_abs = eps_rel [-]; 1e-3 (OSQP's default) is off by N m here
qp_max_iter: 20000       # iteration limit of the QP backend [-]
exp_form: discrete       # discrete | literal (eq. 32 read literally diverges at dt = 10 ms)
exp_reference: jacobian  # jacobian (explicit nominal J_g) | den
