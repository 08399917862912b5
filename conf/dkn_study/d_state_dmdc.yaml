# @package dkn
# c, with A and B's x-block started at the DMDc fit
objective: state
horizon: 10
init: dmdc
tag: study-d
input_rows: unit
