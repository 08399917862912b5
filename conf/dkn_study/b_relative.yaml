# @package dkn
# eq. 19 with the scale-free lifted term, the paper's hyperparameters
objective: relative
tag: study-b
init: identity
input_rows: unit
