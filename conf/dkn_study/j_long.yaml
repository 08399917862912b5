# @package dkn
# h, 20 steps in the loss, discounted by 0.95: conf/dkn/multistep.yaml
objective: state
horizon: 20
discount: 0.95
init: dmdc
monitor: rmse
schedule: cosine
max_epochs: 20
patience: 20
activation: silu
width: 64
blocks: 2
weight_decay: 1.0e-3
lr: 3.0e-4
batch_size: 512
tag: study-j
input_rows: unit
