# Training seeds (docs/seeds.md): seed 0 is the pipeline's own models; every seed of `seeds` trains the rows
# below again (models/<name>_seed<k>) and reruns the closed loop on them (out_dir/seeds/seed<k>/). The tables and
# the report's claims count S = 1 + len(seeds) seeds. The whole of Tables 3-4 over the five seeds:
#   dvc exp run -S 'train.seeds=[1,2,3,4]' -S 'train.den_layers=[1,2,3,4]' -S 'train.dkn_dims=[20,30,40,50]'
seed: 0                  # this run's training seed (a training stage's model; a closed-loop stage's models) [-]
seeds: [1, 2, 3, 4]      # the seeds beside 0: S = 5 (docs/seeds.md: what S buys, what it costs) [-]
den_layers: [3]          # DEN rows trained for every extra seed: the paper's l, the one the controllers use [-]
dkn_dims: [30]           # DKN rows (and their multi-step variant) for every extra seed: the paper's d [-]
