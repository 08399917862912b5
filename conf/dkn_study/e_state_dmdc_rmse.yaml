# @package dkn
# d, early stopping and the kept checkpoint on the validation 10-step RMSE
objective: state
horizon: 10
init: dmdc
monitor: rmse
tag: study-e
input_rows: unit
