# @package dkn
# g, a small encoder (64 wide, 2 blocks), weight decay 1e-3, lr 3e-4, batches of 512
objective: state
horizon: 10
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
tag: study-h
input_rows: unit
