vars:
  - params.yaml

stages:
  simulate:
    cmd: >-
      python -m pipelines.simulate out_dir=${out_dir} seed=${seed}
      sim.num_trajectories=${sim.num_trajectories} sim.steps=${sim.steps}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/simulate.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/datagen.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/lie.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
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
    cmd: python -m pipelines.dataset out_dir=${out_dir} seed=${seed} dataset.split=${dataset.split}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/dataset.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dataset.yaml
      - conf/dataset/default.yaml
      - conf/stage.yaml
      - ${out_dir}/sim/trajectories.parquet
    params:
      - seed
      - dataset
    outs:
      - ${out_dir}/dataset

  train_den:
    matrix:
      l: ${ablation.den_layers}
    cmd: >-
      python -m pipelines.train_den out_dir=${out_dir} seed=${seed} den.hidden_layers=${item.l}
      den.max_epochs=${den.max_epochs}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_den.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/den.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/den/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_den.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - den
    outs:
      - ${out_dir}/models/den_l${item.l}/den.npz
      - ${out_dir}/models/den_l${item.l}/model.ckpt
      - ${out_dir}/models/den_l${item.l}/prediction.png
      - ${out_dir}/models/den_l${item.l}/logs
      - ${out_dir}/recordings/train/den_l${item.l}
      - ${out_dir}/models/den_l${item.l}/metrics.json:
          cache: false

  train_dkn:
    matrix:
      d: ${ablation.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn.d=${item.d}
      dkn.max_epochs=${dkn.max_epochs}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn
    outs:
      - ${out_dir}/models/dkn_d${item.d}/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}/rollout.png
      - ${out_dir}/models/dkn_d${item.d}/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}
      - ${out_dir}/models/dkn_d${item.d}/metrics.json:
          cache: false

  train_dkn_multistep:
    matrix:
      d: ${ablation.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=multistep dkn.d=${item.d}
      dkn.objective=${dkn_multistep.objective} dkn.horizon=${dkn_multistep.horizon}
      dkn.max_epochs=${dkn_multistep.max_epochs}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/multistep.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn_multistep
    outs:
      - ${out_dir}/models/dkn_d${item.d}_multistep/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}_multistep/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}_multistep/rollout.png
      - ${out_dir}/models/dkn_d${item.d}_multistep/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}_multistep
      - ${out_dir}/models/dkn_d${item.d}_multistep/metrics.json:
          cache: false

  train_dkn_bz:
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=input_network
      dkn.objective=${dkn_bz.objective} dkn.horizon=${dkn_bz.horizon}
      dkn.max_epochs=${dkn_bz.max_epochs}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/input_network.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn_bz
    outs:
      - ${out_dir}/models/dkn_d40_bz/dkn.npz
      - ${out_dir}/models/dkn_d40_bz/model.ckpt
      - ${out_dir}/models/dkn_d40_bz/rollout.png
      - ${out_dir}/models/dkn_d40_bz/logs
      - ${out_dir}/recordings/train/dkn_d40_bz
      - ${out_dir}/models/dkn_d40_bz/metrics.json:
          cache: false

  train_dkn_dmdc:
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=dmdc_multistep
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/dmdc_multistep.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
    outs:
      - ${out_dir}/models/dkn_d12_multistep/dkn.npz
      - ${out_dir}/models/dkn_d12_multistep/model.ckpt
      - ${out_dir}/models/dkn_d12_multistep/rollout.png
      - ${out_dir}/models/dkn_d12_multistep/logs
      - ${out_dir}/recordings/train/dkn_d12_multistep
      - ${out_dir}/models/dkn_d12_multistep/metrics.json:
          cache: false

  train_dkn_identity:
    # the paper's DKN started at A = I, B = 0 (conf/dkn/identity.yaml): a reading of the paper's DKN, on every seed
    matrix:
      d: ${train.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=identity dkn.d=${item.d}
      dkn.max_epochs=${dkn.max_epochs}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/identity.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn
    outs:
      - ${out_dir}/models/dkn_d${item.d}_identity/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}_identity/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}_identity/rollout.png
      - ${out_dir}/models/dkn_d${item.d}_identity/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}_identity
      - ${out_dir}/models/dkn_d${item.d}_identity/metrics.json:
          cache: false

  prediction:
    # every lifted model of conf/prediction/default.yaml against the horizon (Table 4 extended)
    cmd: python -m pipelines.prediction out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/prediction.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/data.py
      - ffsr/learn/edmd.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/export.py
      - ffsr/learn/horizon.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/plugins/none.yaml
      - conf/prediction.yaml
      - conf/prediction/default.yaml
      - conf/stage.yaml
      - ${out_dir}/dataset
      - ${out_dir}/models/dkn_d12_multistep/dkn.npz
      - ${out_dir}/models/dkn_d20/dkn.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/models/dkn_d40/dkn.npz
      - ${out_dir}/models/dkn_d50/dkn.npz
      - ${out_dir}/models/dkn_d20_multistep/dkn.npz
      - ${out_dir}/models/dkn_d30_multistep/dkn.npz
      - ${out_dir}/models/dkn_d40_multistep/dkn.npz
      - ${out_dir}/models/dkn_d50_multistep/dkn.npz
      - ${out_dir}/models/dkn_d40_bz/dkn.npz
      - ${out_dir}/models/dkn_d12_multistep/metrics.json
      - ${out_dir}/models/dkn_d20/metrics.json
      - ${out_dir}/models/dkn_d30/metrics.json
      - ${out_dir}/models/dkn_d40/metrics.json
      - ${out_dir}/models/dkn_d50/metrics.json
      - ${out_dir}/models/dkn_d20_multistep/metrics.json
      - ${out_dir}/models/dkn_d30_multistep/metrics.json
      - ${out_dir}/models/dkn_d40_multistep/metrics.json
      - ${out_dir}/models/dkn_d50_multistep/metrics.json
      - ${out_dir}/models/dkn_d40_bz/metrics.json
    outs:
      - ${out_dir}/prediction/horizon.csv
      - ${out_dir}/prediction/curve.csv
      - ${out_dir}/prediction/dmdc.json
      - ${out_dir}/prediction/provenance.json
      - ${out_dir}/prediction/horizon.png
      - ${out_dir}/prediction/metrics.json:
          cache: false

  control_case1:
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/models/dkn_d30_identity/dkn.npz   # readings.models
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/control/case1/metrics.csv
      - ${out_dir}/control/case1/readings.csv
      - ${out_dir}/control/case1/provenance.json
      - ${out_dir}/control/case1/error.csv
      - ${out_dir}/control/case1/timing.csv
      - ${out_dir}/control/case1/timeseries_tfo_mpc.parquet
      - ${out_dir}/control/case1/timeseries_dk_mpc.parquet
      - ${out_dir}/control/case1/timeseries_dk_fosmc.parquet
      - ${out_dir}/control/case1/timeseries_exp_ctfosmc.parquet
      - ${out_dir}/control/case1/trajectory_3d.png
      - ${out_dir}/control/case1/error.png
      - ${out_dir}/control/case1/torques.png
      - ${out_dir}/control/case1/base_attitude.png
      - ${out_dir}/control/case1/solve_time.png
      - ${out_dir}/control/case1/tfo_vs_dk_mpc.png
      - ${out_dir}/recordings/control/case1
      - ${out_dir}/control/case1/metrics.json:
          cache: false

  control_case2:
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/models/dkn_d30_identity/dkn.npz   # readings.models
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/control/case2/metrics.csv
      - ${out_dir}/control/case2/readings.csv
      - ${out_dir}/control/case2/provenance.json
      - ${out_dir}/control/case2/error.csv
      - ${out_dir}/control/case2/timing.csv
      - ${out_dir}/control/case2/timeseries_tfo_mpc.parquet
      - ${out_dir}/control/case2/timeseries_dk_mpc.parquet
      - ${out_dir}/control/case2/timeseries_dk_fosmc.parquet
      - ${out_dir}/control/case2/timeseries_exp_ctfosmc.parquet
      - ${out_dir}/control/case2/trajectory_3d.png
      - ${out_dir}/control/case2/error.png
      - ${out_dir}/control/case2/torques.png
      - ${out_dir}/control/case2/base_attitude.png
      - ${out_dir}/control/case2/solve_time.png
      - ${out_dir}/control/case2/tfo_vs_dk_mpc.png
      - ${out_dir}/recordings/control/case2
      - ${out_dir}/control/case2/metrics.json:
          cache: false

  paper_scale:
    # the start and run length of each case that the paper's Tables 5-6 imply (ffsr/scale.py, docs/control.md)
    cmd: >-
      python -m pipelines.paper_scale out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/paper_scale.py
      - ffsr/artifacts.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/references.py
      - ffsr/report/tables.py
      - ffsr/robot.py
      - ffsr/scale.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/paper_scale.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/scale/default.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/tables/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/paper_scale:      # the reconstruction, small: in git
          cache: false

  control_case1_paper_scale:
    # case 1 from the start and over the length the paper's Table 5 implies (docs/control.md)
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed} case=case1_paper_scale
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/case/case1_paper_scale.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/control/case1_paper_scale
      - ${out_dir}/recordings/control/case1_paper_scale

  control_case2_paper_scale:
    # case 2 from the start and over the length the paper's Table 6 implies (docs/control.md)
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed} case=case2_paper_scale
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/case/case2_paper_scale.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/control/case2_paper_scale
      - ${out_dir}/recordings/control/case2_paper_scale

  monte_carlo:
    # finished episodes persist in ${out_dir}/.cache/monte_carlo/<input hash>/ (not an output): an
    # interrupted repro resumes there
    cmd: >-
      python -m pipelines.monte_carlo out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.episodes=${mc.episodes} mc.duration=${mc.duration} mc.ablation.episodes=${mc.ablation.episodes}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/monte_carlo.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/diagnose.py
      - ffsr/studies/draws.py
      - ffsr/studies/monte_carlo.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/monte_carlo.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/models/dkn_d30_multistep/dkn.npz
      - ${out_dir}/models/dkn_d40_bz/dkn.npz
      - ${out_dir}/models/dkn_d30_identity/dkn.npz
      - ${out_dir}/dataset
    params:
      - seed
      - controller
      - mc
    outs:
      - ${out_dir}/monte_carlo/episodes.parquet
      - ${out_dir}/monte_carlo/summary.csv
      - ${out_dir}/monte_carlo/provenance.json
      - ${out_dir}/monte_carlo/quantiles.csv
      - ${out_dir}/monte_carlo/bad_episodes.csv
      - ${out_dir}/monte_carlo/distributions.png
      - ${out_dir}/monte_carlo/success_vs_draw.png
      - ${out_dir}/monte_carlo/ablation.png
      - ${out_dir}/recordings/monte_carlo
      - ${out_dir}/monte_carlo/metrics.json:
          cache: false

  robustness:
    # where each controller stops succeeding (docs/robustness.md); finished units persist in
    # ${out_dir}/.cache/robustness/<input hash>/ (not an output): an interrupted repro resumes there
    cmd: >-
      python -m pipelines.robustness out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      robustness.episodes=${robustness.episodes} robustness.duration=${robustness.duration}
      robustness.heatmap.episodes=${robustness.heatmap.episodes}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/robustness.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/draws.py
      - ffsr/studies/robustness.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/robot/ffsr6.yaml
      - conf/robustness.yaml
      - conf/robustness/default.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
      - robustness
    outs:
      - ${out_dir}/robustness/units.parquet
      - ${out_dir}/robustness/cells.csv
      - ${out_dir}/robustness/sweep.csv
      - ${out_dir}/robustness/sweep_spread.csv
      - ${out_dir}/robustness/sweep_heavier.csv
      - ${out_dir}/robustness/sweep_disturbance.csv
      - ${out_dir}/robustness/sweep_distance.csv
      - ${out_dir}/robustness/heatmap.csv
      - ${out_dir}/robustness/psi_error.csv
      - ${out_dir}/robustness/provenance.json
      - ${out_dir}/robustness/sweep.png
      - ${out_dir}/robustness/heatmap.png
      - ${out_dir}/robustness/psi_error.png
      - ${out_dir}/robustness/metrics.json:
          cache: false

  capture:
    # the satellite-capture scenario (docs/robustness.md); units persist in ${out_dir}/.cache/capture/
    cmd: >-
      python -m pipelines.capture out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      capture.episodes=${capture.episodes} capture.time=${capture.time} capture.duration=${capture.duration}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/capture.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/capture.py
      - ffsr/studies/draws.py
      - ffsr/study
      - ffsr/variants.py
      - conf/capture.yaml
      - conf/capture/default.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
      - capture
    outs:
      - ${out_dir}/capture/units.parquet
      - ${out_dir}/capture/summary.csv
      - ${out_dir}/capture/recovery.csv
      - ${out_dir}/capture/provenance.json
      - ${out_dir}/capture/recovery.png
      - ${out_dir}/capture/error.png
      - ${out_dir}/recordings/capture
      - ${out_dir}/capture/metrics.json:
          cache: false

  adaptation:
    # what online self-learning buys (docs/adaptation.md); units persist in ${out_dir}/.cache/adaptation/
    cmd: >-
      python -m pipelines.adaptation out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      capture.time=${capture.time} capture.duration=${capture.duration} robustness.duration=${robustness.duration}
      adaptation.capture_episodes=${adaptation.capture_episodes} adaptation.map_episodes=${adaptation.map_episodes}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/adaptation.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/adaptation.py
      - ffsr/studies/capture.py
      - ffsr/studies/draws.py
      - ffsr/studies/robustness.py
      - ffsr/study/inference.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/adaptation.yaml
      - conf/adaptation/default.yaml
      - conf/capture/default.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/robustness/default.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
      - capture.time
      - capture.duration
      - robustness.duration
      - adaptation
    outs:
      - ${out_dir}/adaptation/units.parquet
      - ${out_dir}/adaptation/paired.csv
      - ${out_dir}/adaptation/provenance.json
      - ${out_dir}/adaptation/adaptation.png
      - ${out_dir}/recordings/adaptation
      - ${out_dir}/adaptation/metrics.json:
          cache: false

  # -- training seeds (docs/seeds.md): the rows of train.den_layers / train.dkn_dims again, for every seed of
  # train.seeds (seed 0 is the stages above), then the closed loop on each seed's models
  train_den_seeds:
    matrix:
      seed: ${train.seeds}
      l: ${train.den_layers}
    cmd: >-
      python -m pipelines.train_den out_dir=${out_dir} seed=${seed} den.hidden_layers=${item.l}
      den.max_epochs=${den.max_epochs} train.seed=${item.seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_den.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/den.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/den/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_den.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - den
    outs:
      - ${out_dir}/models/den_l${item.l}_seed${item.seed}/den.npz
      - ${out_dir}/models/den_l${item.l}_seed${item.seed}/model.ckpt
      - ${out_dir}/models/den_l${item.l}_seed${item.seed}/prediction.png
      - ${out_dir}/models/den_l${item.l}_seed${item.seed}/logs
      - ${out_dir}/recordings/train/den_l${item.l}_seed${item.seed}
      - ${out_dir}/models/den_l${item.l}_seed${item.seed}/metrics.json:
          cache: false

  train_dkn_seeds:
    matrix:
      seed: ${train.seeds}
      d: ${train.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn.d=${item.d}
      dkn.max_epochs=${dkn.max_epochs} train.seed=${item.seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn
    outs:
      - ${out_dir}/models/dkn_d${item.d}_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}_seed${item.seed}/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}_seed${item.seed}/rollout.png
      - ${out_dir}/models/dkn_d${item.d}_seed${item.seed}/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}_seed${item.seed}
      - ${out_dir}/models/dkn_d${item.d}_seed${item.seed}/metrics.json:
          cache: false

  train_dkn_multistep_seeds:
    matrix:
      seed: ${train.seeds}
      d: ${train.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=multistep dkn.d=${item.d}
      dkn.objective=${dkn_multistep.objective} dkn.horizon=${dkn_multistep.horizon}
      dkn.max_epochs=${dkn_multistep.max_epochs} train.seed=${item.seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/multistep.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn_multistep
    outs:
      - ${out_dir}/models/dkn_d${item.d}_multistep_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}_multistep_seed${item.seed}/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}_multistep_seed${item.seed}/rollout.png
      - ${out_dir}/models/dkn_d${item.d}_multistep_seed${item.seed}/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}_multistep_seed${item.seed}
      - ${out_dir}/models/dkn_d${item.d}_multistep_seed${item.seed}/metrics.json:
          cache: false

  train_dkn_identity_seeds:
    matrix:
      seed: ${train.seeds}
      d: ${train.dkn_dims}
    cmd: >-
      python -m pipelines.train_dkn out_dir=${out_dir} seed=${seed} dkn=identity dkn.d=${item.d}
      dkn.max_epochs=${dkn.max_epochs} train.seed=${item.seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_train.py
      - pipelines/train_dkn.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/data.py
      - ffsr/learn/dkn.py
      - ffsr/learn/evaluate.py
      - ffsr/learn/exact.py
      - ffsr/learn/export.py
      - ffsr/learn/fit.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/optim.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/record.py
      - ffsr/robot.py
      - ffsr/schema.py
      - conf/dkn/default.yaml
      - conf/dkn/identity.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - conf/train_dkn.yaml
      - ${out_dir}/dataset
    params:
      - seed
      - dkn
    outs:
      - ${out_dir}/models/dkn_d${item.d}_identity_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d${item.d}_identity_seed${item.seed}/model.ckpt
      - ${out_dir}/models/dkn_d${item.d}_identity_seed${item.seed}/rollout.png
      - ${out_dir}/models/dkn_d${item.d}_identity_seed${item.seed}/logs
      - ${out_dir}/recordings/train/dkn_d${item.d}_identity_seed${item.seed}
      - ${out_dir}/models/dkn_d${item.d}_identity_seed${item.seed}/metrics.json:
          cache: false

  control_case1_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed} train.seed=${item.seed}
      record.enabled=false
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d30_identity_seed${item.seed}/dkn.npz   # readings.models
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/seeds/seed${item.seed}/control/case1
      - ${out_dir}/seeds/seed${item.seed}/recordings/control/case1

  control_case2_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed} train.seed=${item.seed}
      record.enabled=false
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d30_identity_seed${item.seed}/dkn.npz   # readings.models
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/seeds/seed${item.seed}/control/case2
      - ${out_dir}/seeds/seed${item.seed}/recordings/control/case2

  control_case1_paper_scale_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed} train.seed=${item.seed}
      case=case1_paper_scale readings.models=[] readings.gains=[]
      record.enabled=false
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/case/case1_paper_scale.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/seeds/seed${item.seed}/control/case1_paper_scale
      - ${out_dir}/seeds/seed${item.seed}/recordings/control/case1_paper_scale

  control_case2_paper_scale_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed} train.seed=${item.seed}
      case=case2_paper_scale readings.models=[] readings.gains=[]
      record.enabled=false
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/case/case2_paper_scale.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/dataset          # controller.model=linear is fitted on its training split
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/seeds/seed${item.seed}/control/case2_paper_scale
      - ${out_dir}/seeds/seed${item.seed}/recordings/control/case2_paper_scale

  monte_carlo_seeds:
    # the ablation without the B(z) model, which trains only for seed 0 (docs/seeds.md)
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.monte_carlo out_dir=${out_dir} seed=${seed} train.seed=${item.seed} record.enabled=false
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.episodes=${mc.episodes} mc.duration=${mc.duration} mc.ablation.episodes=${mc.ablation.episodes}
      mc.ablation.models=[linear,edmdc_poly2,dkn_d30_multistep,dkn_d30_identity,nominal_input]
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/monte_carlo.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/diagnose.py
      - ffsr/studies/draws.py
      - ffsr/studies/monte_carlo.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/monte_carlo.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d30_multistep_seed${item.seed}/dkn.npz
      - ${out_dir}/models/dkn_d30_identity_seed${item.seed}/dkn.npz
      - ${out_dir}/dataset
    params:
      - seed
      - controller
      - mc
    outs:
      - ${out_dir}/seeds/seed${item.seed}/monte_carlo
      - ${out_dir}/seeds/seed${item.seed}/recordings/monte_carlo

  robustness_seeds:
    # the map's nominal cell and its heaviest plant on every seed's models
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.robustness out_dir=${out_dir} seed=${seed} train.seed=${item.seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      robustness.episodes=${robustness.episodes} robustness.duration=${robustness.duration}
      robustness.heatmap.episodes=0 robustness.axes.spread=[0.2] robustness.axes.heavier=[1.0,3.0]
      robustness.axes.disturbance=[1.0] robustness.axes.distance=[inside]
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/robustness.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/draws.py
      - ffsr/studies/robustness.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/robot/ffsr6.yaml
      - conf/robustness.yaml
      - conf/robustness/default.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/dataset
    params:
      - seed
      - controller
      - robustness.episodes
      - robustness.duration
    outs:
      - ${out_dir}/seeds/seed${item.seed}/robustness

  capture_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.capture out_dir=${out_dir} seed=${seed} train.seed=${item.seed} capture.record_episode=-1
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      capture.episodes=${capture.episodes} capture.time=${capture.time} capture.duration=${capture.duration}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/capture.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/capture.py
      - ffsr/studies/draws.py
      - ffsr/study
      - ffsr/variants.py
      - conf/capture.yaml
      - conf/capture/default.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/dataset
    params:
      - seed
      - controller
      - capture
    outs:
      - ${out_dir}/seeds/seed${item.seed}/capture
      - ${out_dir}/seeds/seed${item.seed}/recordings/capture

  tune:
    # every controller's gains tuned with the same budget on seed 0's models and the tuning draws (docs/tuning.md)
    matrix:
      controller: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
    cmd: >-
      python -m pipelines.tune out_dir=${out_dir} seed=${seed} controller.methods=[${item.controller}]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.duration=${mc.duration} tune.trials=${tune.trials} tune.draws=${tune.draws}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/tune.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/draws.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/tuning/objective.py
      - ffsr/tuning/space.py
      - ffsr/tuning/study.py
      - ffsr/variants.py
      - conf/controller/paper.yaml
      - conf/controller/tfo_mpc.yaml
      - conf/mc/default.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/tune.yaml
      - conf/tune/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
    params:
      - seed
      - controller
      - mc.duration
      - tune
    outs:
      - ${out_dir}/tuning/${item.controller}/best.yaml:     # what controller.gains=tuned reads: in git
          cache: false
      - ${out_dir}/tuning/${item.controller}/trials.csv:
          cache: false
      - ${out_dir}/tuning/${item.controller}/importance.csv:
          cache: false
      - ${out_dir}/tuning/${item.controller}/curve.png:
          cache: false
      - ${out_dir}/tuning/${item.controller}/importance.png:
          cache: false
      - ${out_dir}/tuning/${item.controller}/provenance.json
      - ${out_dir}/tuning/${item.controller}/study.journal   # optuna-dashboard opens it

  control_case1_tuned:
    # case 1 with every controller's tuned gains (docs/tuning.md)
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed} controller.gains=tuned
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/tuned/control/case1
      - ${out_dir}/tuned/recordings/control/case1

  control_case2_tuned:
    # case 2 with every controller's tuned gains (docs/tuning.md)
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed} controller.gains=tuned
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/tuned/control/case2
      - ${out_dir}/tuned/recordings/control/case2

  monte_carlo_tuned:
    # the Monte Carlo study with every controller's tuned gains: held-out draws and, over seeds, held-out models
    cmd: >-
      python -m pipelines.monte_carlo out_dir=${out_dir} seed=${seed} controller.gains=tuned
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.episodes=${mc.episodes} mc.duration=${mc.duration} mc.ablation.episodes=0
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/monte_carlo.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/diagnose.py
      - ffsr/studies/draws.py
      - ffsr/studies/monte_carlo.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/monte_carlo.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3/den.npz
      - ${out_dir}/models/dkn_d30/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
      - mc.episodes
      - mc.duration
    outs:
      - ${out_dir}/tuned/monte_carlo
      - ${out_dir}/tuned/recordings/monte_carlo

  control_case1_tuned_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case1 out_dir=${out_dir} seed=${seed} train.seed=${item.seed} record.enabled=false controller.gains=tuned
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case1.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case1.yaml
      - conf/control_case1.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/tuned/seeds/seed${item.seed}/control/case1
      - ${out_dir}/tuned/seeds/seed${item.seed}/recordings/control/case1

  control_case2_tuned_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.control_case2 out_dir=${out_dir} seed=${seed} train.seed=${item.seed} record.enabled=false controller.gains=tuned
      readings.models=[] readings.gains=[]
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/control.py
      - pipelines/control_case2.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/study/lockstep.py
      - ffsr/study/runner.py
      - ffsr/study/store.py
      - ffsr/variants.py
      - conf/case/case2.yaml
      - conf/control_case2.yaml
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/plant/default.yaml
      - conf/plant/uncertain.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
    outs:
      - ${out_dir}/tuned/seeds/seed${item.seed}/control/case2
      - ${out_dir}/tuned/seeds/seed${item.seed}/recordings/control/case2

  monte_carlo_tuned_seeds:
    matrix:
      seed: ${train.seeds}
    cmd: >-
      python -m pipelines.monte_carlo out_dir=${out_dir} seed=${seed} train.seed=${item.seed} record.enabled=false controller.gains=tuned
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.episodes=${mc.episodes} mc.duration=${mc.duration} mc.ablation.episodes=0
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/monte_carlo.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/record.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/diagnose.py
      - ffsr/studies/draws.py
      - ffsr/studies/monte_carlo.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/monte_carlo.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/record/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models/den_l3_seed${item.seed}/den.npz
      - ${out_dir}/models/dkn_d30_seed${item.seed}/dkn.npz
      - ${out_dir}/tuning/tfo_mpc/best.yaml
      - ${out_dir}/tuning/dk_mpc/best.yaml
      - ${out_dir}/tuning/dk_fosmc/best.yaml
      - ${out_dir}/tuning/exp_ctfosmc/best.yaml
    params:
      - seed
      - controller
      - mc.episodes
      - mc.duration
    outs:
      - ${out_dir}/tuned/seeds/seed${item.seed}/monte_carlo
      - ${out_dir}/tuned/seeds/seed${item.seed}/recordings/monte_carlo

  model_swap:
    # every seed's DEN crossed with every seed's lifted model (conf/train/default.yaml's seeds, kept equal to
    # params.yaml's train; tested), on the Monte Carlo's draws (docs/seeds.md)
    cmd: >-
      python -m pipelines.model_swap out_dir=${out_dir} seed=${seed}
      controller.kp=${controller.kp} controller.horizon=${controller.horizon} controller.alpha=${controller.alpha}
      controller.lam=${controller.lam} controller.terminal_scale=${controller.terminal_scale}
      controller.gl_memory=${controller.gl_memory} controller.qp_solver=${controller.qp_solver}
      controller.fractional_horizon=${controller.fractional_horizon}
      controller.model=${controller.model} controller.jacobian=${controller.jacobian}
      controller.adapt=${controller.adapt} controller.adapt_every=${controller.adapt_every}
      controller.forgetting=${controller.forgetting}
      mc.duration=${mc.duration}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/_plugins.py
      - pipelines/_study.py
      - pipelines/model_swap.py
      - ffsr/artifacts.py
      - ffsr/backend.py
      - ffsr/cases.py
      - ffsr/config.py
      - ffsr/control
      - ffsr/data.py
      - ffsr/episode.py
      - ffsr/inertia.py
      - ffsr/interfaces.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/learn/adaptive.py
      - ffsr/learn/edmd.py
      - ffsr/learn/export.py
      - ffsr/learn/input_blocks.py
      - ffsr/learn/linear.py
      - ffsr/learn/nominal.py
      - ffsr/learn/registry.py
      - ffsr/lie.py
      - ffsr/metrics.py
      - ffsr/plugins.py
      - ffsr/provenance.py
      - ffsr/references.py
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/sim.py
      - ffsr/sim_compiled.py
      - ffsr/studies/draws.py
      - ffsr/studies/model_swap.py
      - ffsr/studies/monte_carlo.py
      - ffsr/studies/robustness.py
      - ffsr/study
      - ffsr/variants.py
      - conf/controller/all.yaml
      - conf/controller/paper.yaml
      - conf/mc/default.yaml
      - conf/model_swap.yaml
      - conf/model_swap/default.yaml
      - conf/plant/default.yaml
      - conf/plugins/none.yaml
      - conf/readings/default.yaml
      - conf/robot/ffsr6.yaml
      - conf/sim/default.yaml
      - conf/stage.yaml
      - conf/train/default.yaml
      - ${out_dir}/models          # every seed's models (train.seeds)
      - ${out_dir}/dataset
    params:
      - seed
      - controller
      - mc.duration
    outs:
      - ${out_dir}/model_swap/episodes.parquet
      - ${out_dir}/model_swap/provenance.json
      - ${out_dir}/model_swap/summary.csv:
          cache: false
      - ${out_dir}/model_swap/models.csv:
          cache: false
      - ${out_dir}/model_swap/metrics.json:
          cache: false

  tables:
    # collects the models listed in conf/tables/default.yaml (kept equal to params.yaml's ablation; tested)
    # the seeds it counts are conf/train/default.yaml's (kept equal to params.yaml's train; tested)
    cmd: python -m pipelines.tables out_dir=${out_dir} seed=${seed}
    deps:
      - pipelines/__init__.py
      - pipelines/_app.py
      - pipelines/tables.py
      - ffsr/artifacts.py
      - ffsr/config.py
      - ffsr/data.py
      - ffsr/inertia.py
      - ffsr/io.py
      - ffsr/kernels.py
      - ffsr/metrics.py
      - ffsr/plots.py
      - ffsr/report
      - ffsr/robot.py
      - ffsr/schema.py
      - ffsr/studies/seeds.py
      - ffsr/study/inference.py
      - ffsr/study/stats.py
      - ffsr/tuning/objective.py
      - conf/readings/default.yaml
      - conf/stage.yaml
      - conf/tables.yaml
      - conf/tables/default.yaml
      - conf/train/default.yaml
      - ${out_dir}/models          # every seed's models (train.seeds): their metrics.json
      - ${out_dir}/seeds           # every seed's closed-loop outputs
      - ${out_dir}/models/den_l1/metrics.json
      - ${out_dir}/models/den_l2/metrics.json
      - ${out_dir}/models/den_l3/metrics.json
      - ${out_dir}/models/den_l4/metrics.json
      - ${out_dir}/models/dkn_d20/metrics.json
      - ${out_dir}/models/dkn_d30/metrics.json
      - ${out_dir}/models/dkn_d40/metrics.json
      - ${out_dir}/models/dkn_d50/metrics.json
      - ${out_dir}/models/dkn_d20_multistep/metrics.json
      - ${out_dir}/models/dkn_d30_multistep/metrics.json
      - ${out_dir}/models/dkn_d40_multistep/metrics.json
      - ${out_dir}/models/dkn_d50_multistep/metrics.json
      - ${out_dir}/prediction/horizon.csv
      - ${out_dir}/prediction/dmdc.json
      - ${out_dir}/prediction/provenance.json
      - ${out_dir}/control/case1/metrics.csv
      - ${out_dir}/control/case1/readings.csv
      - ${out_dir}/control/case1/provenance.json
      - ${out_dir}/control/case2/metrics.csv
      - ${out_dir}/control/case2/readings.csv
      - ${out_dir}/control/case2/provenance.json
      - ${out_dir}/control/case1_paper_scale
      - ${out_dir}/control/case2_paper_scale
      - ${out_dir}/paper_scale/reconstruction.json
      - ${out_dir}/monte_carlo/summary.csv
      - ${out_dir}/monte_carlo/episodes.parquet
      - ${out_dir}/monte_carlo/provenance.json
      - ${out_dir}/monte_carlo/bad_episodes.csv
      - ${out_dir}/model_swap/episodes.parquet
      - ${out_dir}/model_swap/models.csv
      - ${out_dir}/model_swap/provenance.json
      - ${out_dir}/robustness/sweep.csv
      - ${out_dir}/robustness/psi_error.csv
      - ${out_dir}/robustness/units.parquet
      - ${out_dir}/robustness/provenance.json
      - ${out_dir}/capture/recovery.csv
      - ${out_dir}/capture/summary.csv
      - ${out_dir}/capture/provenance.json
      - ${out_dir}/adaptation/paired.csv
      - ${out_dir}/adaptation/units.parquet
      - ${out_dir}/adaptation/provenance.json
      - ${out_dir}/tuning         # every controller's study (trials.csv, best.yaml, importance.csv)
      - ${out_dir}/tuned          # the closed-loop stages with the tuned gains, every seed
      - docs/split_study.csv
      - docs/choices.md
    outs:
      - ${out_dir}/tables:       # the tables, the claims over seeds and the report's figures: in git
          cache: false
      - ${out_dir}/report.md:
          cache: false
      - ${out_dir}/report:        # the report's sections, a page each
          cache: false
      - ${out_dir}/claims.json:   # every claim with its text, numbers, readings and verdict
          cache: false
    metrics:                      # the only metrics: a file per claim and per controller (ffsr/report/metrics.py)
      - ${out_dir}/metrics:
          cache: false

plots:
  - dkn_ablation:
      template: linear
      x: d
      y:
        outputs/tables/table4_dkn.csv: [rmse_ours, rmse_paper, dmdc_rmse]
  - case1_error:
      template: linear
      x: t
      y:
        outputs/control/case1/error.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - case2_error:
      template: linear
      x: t
      y:
        outputs/control/case2/error.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - mc_rmse_quantiles:
      template: linear
      x: quantile
      y:
        outputs/monte_carlo/quantiles.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - prediction_horizon:
      template: linear
      x: step
      y:
        outputs/prediction/curve.csv: [linear, edmdc_poly2, dkn_d30, dkn_d30_multistep, dkn_d40_bz]
  - robustness_heavier:
      template: linear
      x: value
      y:
        outputs/robustness/sweep_heavier.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - robustness_spread:
      template: linear
      x: value
      y:
        outputs/robustness/sweep_spread.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - robustness_disturbance:
      template: linear
      x: value
      y:
        outputs/robustness/sweep_disturbance.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - capture_recovery:
      template: linear
      x: mass
      y:
        outputs/capture/recovery.csv: [tfo_mpc, dk_mpc, dk_fosmc, exp_ctfosmc]
  - outputs/adaptation/adaptation.png
  - outputs/robustness/heatmap.png
  - outputs/robustness/sweep.png
  - outputs/capture/error.png
  - outputs/monte_carlo/distributions.png
  - outputs/prediction/horizon.png
