"""The report: tables beside the paper's values (tables.py), the paper's claims as objects tested against
our numbers (claims.py, closed_loop.py, learning.py), the studies beyond the paper (study.py), and the
whole page assembled from the numbers and the run's own settings (document.py)."""
