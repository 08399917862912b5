# controller=dk_mpc: the paper's hyperparameters (paper.yaml), running only dk_mpc.
defaults:
  - paper
  - _self_
methods: [dk_mpc]
