vars:
  - params.yaml

stages:
  simulate:
    cmd: >-
      python -m pipelines.simulate out_dir=${out_dir} seed=${seed}
      sim.num_trajectories=${sim.num_trajectories} sim.steps=${sim.steps}
    deps:
      - pipelines/_app.py
      - pipelines/simulate.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/control/velocity_loop.py
      - ffsr/data.py
      - ffsr/datagen.py
      - ffsr/episode.py
      - ffsr/io.py
      - ffsr/lie.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/sim.py
      - conf/plant/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/simulate.yaml
      - conf/stage.yaml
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
      - pipelines/_app.py
      - pipelines/dataset.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/io.py
      - ffsr/robot.py
      - conf/dataset.yaml
      - conf/dataset/default.yaml
      - conf/stage.yaml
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
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_den.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/io.py
      - ffsr/learn/data.py
      - ffsr/learn/den.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - conf/den/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train_den.yaml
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
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/io.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - conf/dkn/default.yaml
      - conf/stage.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
    outs:
      - ${out_dir}/models/dkn_d${item.d}
      - ${out_dir}/recordings/train/dkn_d${item.d}

  control_case1:
    cmd: python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/_app.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control/dk_fosmc.py
      - ffsr/control/dk_mpc.py
      - ffsr/control/exp_ctfosmc.py
      - ffsr/control/factory.py
      - ffsr/control/gl.py
      - ffsr/control/joint_reference.py
      - ffsr/control/mpc.py
      - ffsr/control/qp.py
      - ffsr/control/tfo_mpc.py
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/io.py
      - ffsr/learn/export.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/sim.py
      - conf/case/case1.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
    params:
      - seed
    outs:
      - ${out_dir}/control/case1
      - ${out_dir}/recordings/control/case1

  control_case2:
    cmd: python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/_app.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control/dk_fosmc.py
      - ffsr/control/dk_mpc.py
      - ffsr/control/exp_ctfosmc.py
      - ffsr/control/factory.py
      - ffsr/control/gl.py
      - ffsr/control/joint_reference.py
      - ffsr/control/mpc.py
      - ffsr/control/qp.py
      - ffsr/control/tfo_mpc.py
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/io.py
      - ffsr/learn/export.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/sim.py
      - conf/case/case2.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
    params:
      - seed
    outs:
      - ${out_dir}/control/case2
      - ${out_dir}/recordings/control/case2

  tables:
    # collects the models listed in conf/tables/default.yaml (kept equal to params.yaml's ablation; tested)
    cmd: python -m pipelines.tables out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/_app.py
      - pipelines/tables.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/io.py
      - ffsr/learn/data.py
      - ffsr/learn/evaluate.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/report.py
      - ffsr/robot.py
      - conf/dkn/default.yaml
      - conf/stage.yaml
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
      - ${out_dir}/control/case1/metrics.csv
      - ${out_dir}/control/case2/metrics.csv
    outs:
      - ${out_dir}/tables
