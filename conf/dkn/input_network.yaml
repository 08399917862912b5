# dkn=input_network: z+ = A z + (B + G(theta)) u, a state-dependent input matrix (docs/learning.md): the
# joints accelerate by H*(theta)^-1 u, which a constant B cannot carry. State objective over the metric's
# 10 steps, DMDc start, cosine schedule, early stopping on the validation 10-step RMSE.
defaults:
  - default
  - _self_
d: 40
tag: bz                  # models/dkn_d40_bz
objective: state
width: 256
blocks: 2
input: network
input_width: 256
horizon: 10
init: dmdc
input_rows: unit         # B in the scaled units (its own study chose the rest)
schedule: cosine
monitor: rmse
weight_decay: 1.0e-3
max_epochs: 30
patience: 30
