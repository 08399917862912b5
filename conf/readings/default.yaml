# Other fair readings of what the paper leaves open; every paper claim is tested again under each
# (docs/control.md "Readings of the gains", docs/learning.md "A DKN whose input matrix is identified").
# The lifted models that read the paper's DKN otherwise: the DKN started at A = I, B = 0 (variant <controller>@<model>,
# run by every controller that uses a model).
models: [dkn_d30_identity]
# The other reading of each sliding-mode baseline's gains, on controller.model: '<controller>:<key>=<value>'
# (variant <controller>[<key>=<value>]).
gains: ["dk_fosmc:dk_form=discrete", "exp_ctfosmc:exp_form=literal"]
