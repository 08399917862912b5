# @package dkn
# the paper's objective and hyperparameters (Table 4's model)
tag: study-a
init: identity
input_rows: unit
