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
