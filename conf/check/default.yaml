# `python -m pipelines.check` (docs/reproducibility.md): a slice of the chain rerun into a scratch folder and
# compared with the committed run (HEAD:dvc.lock and reference/).
stages: [simulate, dataset, train_den@1, train_dkn@30]   # rerun in this order; each reads what the previous wrote
scratch: /tmp/ffsr-check     # its outputs/ stands for out_dir; emptied before the run
prefix: ""                 # put before every stage's interpreter, e.g. "qemu-x86_64 -cpu Haswell" (another CPU)
