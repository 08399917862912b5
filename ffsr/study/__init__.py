"""What every study shares, apart from the studies themselves (``ffsr.studies``): the runner (store, shards,
workers, progress), the lockstep batches of plants, the statistics."""
