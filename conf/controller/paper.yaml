# The controllers' hyperparameters of paper section 6.1 (eqs. 22-33); docs/control.md. Selected through
# conf/controller/{all,tfo_mpc,dk_mpc,dk_fosmc,exp_ctfosmc}.yaml, which set `methods`. Every key sits flat
# in `controller`; ffsr/config.py groups them by the constructors that read them (the paper's "all other
# hyperparameters remaining identical": the shared groups).
methods: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]   # registry names (ffsr/control/registry.py) or plug-ins
model: dkn_d30           # lifted model (ffsr/learn/registry.py): dkn_d<d>, linear, or a plug-in [-]
jacobian: den_l3         # Jacobian model of eq. 22 (ffsr/learn/registry.py): den_l<l> [-]
backend: numpy           # numpy (the reference step) | numba (compiled, the same torques bit for bit; docs/control.md) | auto (numba where it checks out here, else numpy)
gains: paper             # paper (these keys' values) | tuned (outputs/tuning/<controller>/best.yaml on top: docs/tuning.md)
# reference layer (eqs. 22-23): every controller
kp: 1.0                  # k_p of eq. 22 [1/s]
# MPC (eqs. 26-28, 30): TFO-MPC, DK-MPC
horizon: 9               # N_p [steps]
Qz: [20, 20, 20, 20, 20, 20, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]               # diag(20 I6, 0.2 I6) [-]
terminal_scale: 10.0     # Q_N = 10 Q_z [-]
R: [0.001, 0.001, 0.001, 0.01, 0.01, 0.1]                               # diag(0.001 I3, 0.01 I2, 0.1) [-]
qp_solver: daqp          # daqp (exact, the studies 1.6-1.8x faster: docs/control.md) | osqp
osqp_eps: 1.0e-8         # OSQP eps_abs = eps_rel [-]; 1e-3 (OSQP's default) is off by N m here
qp_max_iter: 20000       # iteration limit of the QP backend [-]
# fractional term (eq. 25): TFO-MPC, DK-FOSMC, Exp-CTFOSMC
alpha: 0.5               # D^(alpha - 1) = a fractional integral of order 0.5 [-]
lam: 0.6                 # lambda of [e]^lambda [-]
xi: [5, 5, 5, 5, 5, 5, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]               # diag(5 I6, 0.05 I6) [-]
gl_memory: 500           # L of eq. 9: 5 s of errors at dt = 10 ms [steps]
# sliding surface (eq. 31): DK-FOSMC, Exp-CTFOSMC
K: [200, 200, 200, 200, 200, 200, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]          # diag(200 I6, 0.2 I6) [-]
# TFO-MPC's own
fractional_horizon: frozen   # frozen | fixed_point (docs/control.md)
fixed_point_iterations: 2    # QP solves per step when fixed_point [-]
# DK-FOSMC's own (eq. 31)
dk_form: literal         # literal (eq. 31 as printed: rate pole 0.80) | discrete (bracket x dT: rate pole 0.998; docs/control.md)
# Exp-CTFOSMC's own (eqs. 32-33)
Kv: [20000, 20000, 20000, 20000, 20000, 20000, 20, 20, 20, 20, 20, 20]   # diag(20000 I6, 20 I6) [-]
exp_form: discrete       # discrete (bracket x dT: rate pole 0.80) | literal (eq. 32 as printed: rate pole -19, diverges; docs/control.md)
exp_reference: jacobian  # jacobian (explicit nominal J_g) | den (the learned Jacobian model)
# online self-learning of the lifted model in the MPCs (docs/adaptation.md); none = the paper's fixed model
adapt: none              # none | rls ([A B] + Jacobian) | rls_model ([A B]) | rls_input (B) | rls_jacobian
adapt_every: 10          # model updates between rebuilding the QP's maps [steps]
forgetting: 0.995        # RLS forgetting toward the trained model: memory ~ 1 / (1 - 0.995) = 200 steps = 2 s [-]
covariance_init: 1.0     # P_0 = this x I [-]
outlier_factor: 10.0     # skip a transition whose error exceeds 10x the running RMS (the grasp's impulse) [-]
spectral_margin: 0.01    # publish an adapted A only if rho(A) <= max(rho(A_0), 1) + this [-]
