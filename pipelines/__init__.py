"""The stages, one Hydra app each. Importing the package pins the numerical kernels first (``ffsr.kernels``):
every ``python -m pipelines.<stage>`` gives the same bytes on any x86-64 CPU with AVX2."""
from ffsr.kernels import pin

pin()
