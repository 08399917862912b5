# `python -m pipelines.verify` (docs/reproducibility.md): this workspace's outputs against dvc.lock and reference/.
root: .                  # the DVC project: its dvc.lock, its workspace
reference: reference     # committed reference numbers, one JSON per stage (relative to root)
refresh: false           # true: write the reference of this workspace (its outputs must equal dvc.lock's)
