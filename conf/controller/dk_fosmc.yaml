# controller=dk_fosmc: the paper's hyperparameters (paper.yaml), running only dk_fosmc.
defaults:
  - paper
  - _self_
methods: [dk_fosmc]
