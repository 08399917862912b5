"""Controllers: one module each, all implementing :class:`ffsr.episode.Controller`."""
