# Stage prediction: every model's open-loop error against the horizon on the held-out trajectories
# (docs/learning.md). Names of ffsr/learn/registry.py (or plug-ins); their training stages come first.
models: [linear, dkn_d12_multistep, edmdc_poly2, edmdc_rbf100, dkn_d20, dkn_d30, dkn_d40, dkn_d50,
         dkn_d20_multistep, dkn_d30_multistep, dkn_d40_multistep, dkn_d50_multistep, dkn_d40_bz]
horizons: [1, 10, 50, 100]   # predicted steps of the table; 10 is Table 4's metric [steps]
split: test                  # test | val
