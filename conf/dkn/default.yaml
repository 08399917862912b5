# DKN (eqs. 17-19): ResNet encoder, z = [x; Phi(x)] in R^d, z+ = A z + B u. Paper: 3 blocks of 256, ReLU,
# d = 30, S = 9, alpha1 = alpha2 = 1, Adam lr 1e-3. These defaults are the paper's model, with the two choices it
# leaves open that identify B (docs/learning.md, "A DKN whose input matrix is identified"): A's and B's x-block start
# at the least-squares fit, and B's x-rows are trained in units of that fit's rows. conf/dkn/identity.yaml is the
# same model started at A = I, B = 0 in the scaled units; conf/dkn/{multistep,input_network,dmdc_multistep}.yaml
# are the other models.
d: 30                    # lifted dimension (>= 12; 12 = no lifting) [-]
blocks: 3                # residual blocks [-]
width: 256               # neurons per layer [-]
activation: relu         # relu | silu | tanh (eq. 17: ReLU)
horizon: 9               # S, prediction steps in the loss [-]
objective: paper         # paper (eq. 19) | state (predicted x only) | relative (eq. 19, scale-free lifted term)
discount: 1.0            # state objective: weight gamma^(i-1) of predicted step i [-]
alpha1: 1.0              # weight of the lifted-space term [-]
alpha2: 1.0              # weight of the state term [-]
init: dmdc               # identity (A = I, B = 0) | dmdc (x-block of A and B from the least-squares fit)
input_rows: dmdc         # unit | dmdc (B's x-rows trained in units of the DMDc fit's row RMS: Adam's step the same share of every row)
input: constant          # constant (the paper's B) | network (B + G(theta), a state-dependent input matrix)
input_width: 128         # neurons per layer of G [-]
schedule: constant       # constant | cosine (learning rate over the epochs)
monitor: loss            # loss | rmse: what early stopping and the kept checkpoint watch on the validation split
tag: ''                  # appended to the model's folder name
eval_steps: 10           # steps of the test metric (Table 4: ten-step prediction) [-]
lr: 1.0e-3               # Adam learning rate [-]
weight_decay: 0.0        # AdamW decoupled weight decay; 0 = plain Adam (paper) [-]
batch_size: 256          # windows per step [-]
max_epochs: 40           # [-]
patience: 3              # epochs without val/loss improvement before stopping: the paper's DKN is best after epoch 1 on every d and seed measured (docs/learning.md) [-]
min_delta: 1.0e-3        # relative improvement that counts [-]
threads: 1               # torch threads (0 = cores / jobs running at once); 1 beside the BLAS threads: two pools spinning on two cores cost 4-8x [-]
blas_threads: 2          # OpenBLAS threads of the network's products: part of the model's bits, the same on every machine [-]
