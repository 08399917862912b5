# dkn=multistep: the DKN with a constant B trained so that it cannot collapse, chosen on the validation
# split by the DKN study (docs/dkn_study.csv, study j): the predicted state only, 20 steps discounted by 0.95,
# a small SiLU encoder, DMDc start, cosine schedule, early stopping on the validation 10-step RMSE; one torch
# thread, so the numbers do not depend on how many jobs run at once. Table 4's second column
# (`train_dkn_multistep@<d>`).
defaults:
  - default
  - _self_
tag: multistep           # models/dkn_d<d>_multistep
objective: state
activation: silu
width: 64
blocks: 2
horizon: 20
discount: 0.95
init: dmdc
input_rows: unit         # B in the scaled units (its own study chose the rest)
schedule: cosine
monitor: rmse
lr: 3.0e-4
weight_decay: 1.0e-3
batch_size: 512
max_epochs: 20
patience: 20
threads: 1
