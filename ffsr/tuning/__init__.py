"""Equal-budget tuning of the controllers' gains (docs/tuning.md): the search space each controller declares
(``space``), the one objective every study minimises (``objective``), the Optuna study (``study``)."""
