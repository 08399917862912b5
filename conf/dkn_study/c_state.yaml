# @package dkn
# the predicted state only over the 10 steps of the metric, the paper's hyperparameters
objective: state
horizon: 10
tag: study-c
init: identity
input_rows: unit
