# Tables 3-4: which ablation models to collect, and the paper's values printed beside ours.
den_layers: [1, 2, 3, 4]         # l of the DEN models (outputs/models/den_l{l})
dkn_dims: [20, 30, 40, 50]       # d of the DKN models (outputs/models/dkn_d{d})
paper_table3:                    # one-step RMSE of p_e [m]
  1: 9.87e-5
  2: 8.45e-5
  3: 6.65e-5
  4: 6.82e-5
paper_table4:                    # ten-step RMSE of x [paper gives no unit]
  20: 12.10e-2
  30: 8.74e-2
  40: 8.39e-2
  50: 8.31e-2
flat_tolerance: 0.1              # relative change below which the DKN curve counts as flat [-]
