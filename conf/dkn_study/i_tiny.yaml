# @package dkn
# h, a tiny encoder (32 wide, 1 block)
objective: state
horizon: 10
init: dmdc
monitor: rmse
schedule: cosine
max_epochs: 20
patience: 20
activation: silu
width: 32
blocks: 1
weight_decay: 1.0e-3
lr: 3.0e-4
batch_size: 512
tag: study-i
input_rows: unit
