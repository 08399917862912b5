# controller=all: the paper's hyperparameters (paper.yaml), running all four controllers.
defaults:
  - paper
  - _self_
methods: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
