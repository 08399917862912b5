# @package dkn
# e, cosine learning-rate schedule
objective: state
horizon: 10
init: dmdc
monitor: rmse
schedule: cosine
max_epochs: 20
patience: 20
tag: study-f
input_rows: unit
