# dk_mpc's tuned gains: what controller.gains=tuned sets (docs/tuning.md). Written by
# python -m pipelines.tune controller=dk_mpc; `params` are the study's (an array gain's: its scale).
controller: dk_mpc
trial: 24
objective: 0.10319898603582293
paper_objective: 4.559140081152405
trials: 40
draws: 32
params: {kp: 3.8266525556780437, R: 1.7714000351065124, terminal_scale: 2.2020185133224}
gains:
  kp: 3.8266525556780437
  R: [0.0017714000351065125, 0.0017714000351065125, 0.0017714000351065125, 0.017714000351065125, 0.017714000351065125, 0.17714000351065126]
  terminal_scale: 2.2020185133224
