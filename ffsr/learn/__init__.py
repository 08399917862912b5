"""Learning: the DEN and DKN LightningModules, their data, training, metrics and exports."""
