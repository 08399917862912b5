# controller=tfo_mpc: the paper's hyperparameters (paper.yaml), running only tfo_mpc.
defaults:
  - paper
  - _self_
methods: [tfo_mpc]
