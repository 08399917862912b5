# Tables 3-4: which ablation models to collect, and the paper's values printed beside ours.
den_layers: [1, 2, 3, 4]         # l of the DEN models (outputs/models/den_l{l})
dkn_dims: [20, 30, 40, 50]       # d of the DKN models (outputs/models/dkn_d{d})
dkn_second: multistep            # Table 4's second column: models dkn_d{d}_<this tag> ('' = none)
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
significance: 0.01               # every paired test of the report rejects equality below this p [-]
cases: [1, 2]                    # control cases collected from outputs/control/case{n}/metrics.csv
case_variants: [paper_scale]     # and their variants, where they ran (outputs/control/case{n}_{variant}): the paper's scale
success_readings: [0.005, 0.02]  # [m] the success threshold drawn at 0.5 and 2 cm too: readings of the verdict (the study's is mc.success_tolerance)
model_readings: ${readings.models}   # other readings of the paper's DKN (conf/readings): their variants stand in for the default's
paper_table5:                    # case 1; columns: TFO-MPC, DK-MPC, DK-FOSMC, Exp-CTFOSMC
  rmse: [0.124, 0.168, 0.122, 0.127]     # [m]
  itse: [830.0, 3600.0, 860.0, 1040.0]   # sum_k k ||e_k||^2 [m^2]
  isci: [1490.0, 660.0, 1830.0, 1820.0]  # sum_k ||u_k||^2 [N^2 m^2]
paper_table6:                    # case 2
  rmse: [0.0284, 0.0424, 0.0296, 0.0306]
  itse: [370.0, 7820.0, 2030.0, 2170.0]
  isci: [782.0, 311.0, 877.0, 897.0]
