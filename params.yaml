# Knobs that DVC passes to the Hydra stages as explicit overrides (see dvc.yaml), so that
# `dvc exp run -S controller.lam=0.7` reruns exactly the stages downstream of the knob. Every value here
# equals its default in conf/ (tested): a stage run by hand and one run by dvc agree.
out_dir: outputs
seed: 0
sim:
  num_trajectories: 20
  steps: 5000
dataset:
  split: trajectory      # trajectory | window (the split study, docs/learning.md)
den:
  max_epochs: 250
dkn:
  max_epochs: 40
dkn_multistep:           # Table 4's second column, models/dkn_d<d>_multistep (conf/dkn/multistep.yaml)
  objective: state       # state | relative
  horizon: 20            # prediction steps in the loss [-]
  max_epochs: 20
dkn_bz:                  # the state-dependent input matrix, models/dkn_d40_bz (conf/dkn/input_network.yaml)
  objective: state
  horizon: 10
  max_epochs: 30
ablation:                # Tables 3-4: one DVC matrix stage per value
  den_layers: [1, 2, 3, 4]
  dkn_dims: [20, 30, 40, 50]
train:                   # training seeds (conf/train/default.yaml, docs/seeds.md): S = 1 + len(seeds)
  seeds: [1, 2, 3, 4]    # the seeds beside 0 (the pipeline's own models)
  den_layers: [3]        # DEN rows trained for every seed: the paper's l, the controllers' Jacobian model
  dkn_dims: [30]         # DKN rows (and their multi-step variant): the paper's d, the controllers' model
controller:              # the scalar controller knobs of conf/controller/paper.yaml
  model: dkn_d30         # the lifted model (ffsr/learn/registry.py): dkn_d<d>, linear, a plug-in
  jacobian: den_l3       # the Jacobian model of eq. 22
  kp: 1.0
  horizon: 9
  alpha: 0.5
  lam: 0.6
  terminal_scale: 10.0
  gl_memory: 500
  qp_solver: daqp
  fractional_horizon: frozen
  adapt: none            # online self-learning in the MPCs: none (the paper) | rls | rls_model | rls_jacobian
  adapt_every: 10
  forgetting: 0.995
mc:                      # conf/mc/default.yaml
  episodes: 100
  duration: 20.0
  ablation:
    episodes: 100
robustness:              # conf/robustness/default.yaml
  episodes: 30           # per cell of the one-axis sweeps
  duration: 10.0
  heatmap:
    episodes: 10
capture:                 # conf/capture/default.yaml
  episodes: 30           # per payload mass
  time: 0.5              # the grasp [s]
  duration: 10.0
adaptation:              # conf/adaptation/default.yaml: fixed against adaptive, paired
  capture_episodes: 30   # per payload mass
  map_episodes: 30       # per map cell
tune:                    # conf/tune/default.yaml: the budget every controller gets
  trials: 40
  draws: 32
