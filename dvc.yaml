vars:
  - params.yaml

stages:
  simulate:
    cmd: >-
      python -m pipelines.simulate out_dir=${out_dir} seed=${seed}
      sim.num_trajectories=${sim.num_trajectories} sim.steps=${sim.steps}
    deps:
      - pipelines/simulate.py
      - pipelines/_app.py
      - ffsr/config.py
      - ffsr/robot.py
      - ffsr/lie.py
      - ffsr/sim.py
      - ffsr/datagen.py
      - ffsr/data.py
      - ffsr/io.py
      - ffsr/record.py
      - conf/stage.yaml
      - conf/simulate.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/record/default.yaml
    params:
      - seed
      - sim
    outs:
      - ${out_dir}/sim
      - ${out_dir}/robot
      - ${out_dir}/recordings/simulate

  dataset:
    cmd: python -m pipelines.dataset out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/dataset.py
      - pipelines/_app.py
      - ffsr/data.py
      - ffsr/config.py
      - conf/stage.yaml
      - conf/dataset.yaml
      - conf/dataset/default.yaml
      - ${out_dir}/sim/trajectories.parquet
    params:
      - seed
    outs:
      - ${out_dir}/dataset

  train_den:
    matrix:
      l: ${ablation.den_layers}
    cmd: python -m pipelines.train_den out_dir=${out_dir} seed=${seed} den.hidden_layers=${item.l}
    deps:
      - pipelines/train_den.py
      - pipelines/_train.py
      - pipelines/_app.py
      - ffsr/learn
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/config.py
      - conf/stage.yaml
      - conf/train_den.yaml
      - conf/den/default.yaml
      - ${out_dir}/dataset
    params:
      - seed
    outs:
      - ${out_dir}/models/den_l${item.l}
      - ${out_dir}/recordings/train/den_l${item.l}

  train_dkn:
    matrix:
      d: ${ablation.dkn_dims}
    cmd: python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn.d=${item.d}
    deps:
      - pipelines/train_dkn.py
      - pipelines/_train.py
      - pipelines/_app.py
      - ffsr/learn
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/config.py
      - conf/stage.yaml
      - conf/train_dkn.yaml
      - conf/dkn/default.yaml
      - ${out_dir}/dataset
    params:
      - seed
    outs:
      - ${out_dir}/models/dkn_d${item.d}
      - ${out_dir}/recordings/train/dkn_d${item.d}

  tables:
    # collects the models listed in conf/tables/default.yaml (kept equal to params.yaml's ablation; tested)
    cmd: python -m pipelines.tables out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/tables.py
      - pipelines/_train.py
      - ffsr/learn/evaluate.py
      - ffsr/plots.py
      - conf/tables.yaml
      - conf/tables/default.yaml
      - ${out_dir}/dataset
      - ${out_dir}/models/den_l1/metrics.json
      - ${out_dir}/models/den_l2/metrics.json
      - ${out_dir}/models/den_l3/metrics.json
      - ${out_dir}/models/den_l4/metrics.json
      - ${out_dir}/models/dkn_d20/metrics.json
      - ${out_dir}/models/dkn_d30/metrics.json
      - ${out_dir}/models/dkn_d40/metrics.json
      - ${out_dir}/models/dkn_d50/metrics.json
    outs:
      - ${out_dir}/tables
