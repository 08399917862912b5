# @package dkn
# f, SiLU encoder (smooth: the drift is quadratic in the rates)
objective: state
horizon: 10
init: dmdc
monitor: rmse
schedule: cosine
max_epochs: 20
patience: 20
activation: silu
tag: study-g
input_rows: unit
