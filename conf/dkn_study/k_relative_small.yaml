# @package dkn
# h's regularisation with the relative objective
objective: relative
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
tag: study-k
input_rows: unit
