# dkn=dmdc_multistep: no lifting (d = 12), x+ = A x + B u fitted on the 10-step state loss instead of the
# one-step least squares (Table 4's extended rows, docs/learning.md).
defaults:
  - default
  - _self_
d: 12
tag: multistep           # models/dkn_d12_multistep
objective: state
horizon: 10
init: dmdc
input_rows: unit         # B in the scaled units (its own study chose the rest)
schedule: cosine
monitor: rmse
max_epochs: 20
patience: 20
