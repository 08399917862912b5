# dkn=identity: the paper's DKN started at A = I, B = 0 with B trained in the scaled units of x and u (the first
# reading of what the paper leaves open). After one epoch B's position rows are Adam's noise (docs/learning.md):
# kept as a reading of the paper's DKN, models/dkn_d<d>_identity.
defaults:
  - default
  - _self_
tag: identity
init: identity
input_rows: unit
