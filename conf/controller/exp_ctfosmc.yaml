# controller=exp_ctfosmc: the paper's hyperparameters (paper.yaml), running only exp_ctfosmc.
defaults:
  - paper
  - _self_
methods: [exp_ctfosmc]
