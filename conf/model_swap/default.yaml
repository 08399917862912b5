# Which network carries a training run's closed-loop result (docs/seeds.md): the Monte Carlo draws with the DEN of
# one training seed and the lifted model (controller.model) of another.
seeds: []                # the training seeds crossed; [] = 0 and every seed of train.seeds (S x S pairings) [-]
episodes: 100            # the Monte Carlo draws 0 .. episodes - 1 of each pairing (mc.episodes: the whole study) [-]
psi_every: 50            # control steps between two checks of the DEN's Jacobian along a run [-]
