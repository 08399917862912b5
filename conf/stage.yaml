# Keys every stage takes. Hydra writes nothing of its own: fixed run dir, no .hydra/, log to stdout.
out_dir: outputs         # every input is read from and every output written under this folder
seed: 0
hydra:
  run:
    dir: .
  sweep:
    dir: ${out_dir}/.multirun/${hydra.job.name}   # sweep provenance (multirun.yaml), one per stage
    subdir: ${hydra.job.num}
  output_subdir: null
  job:
    chdir: false
