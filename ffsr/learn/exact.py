"""Square roots and logarithms of CPU tensors that are the same bits on every CPU.

torch's CPU ``sqrt`` and ``log`` go through MKL's vector math (VML), which picks its code by the CPU it finds and is
not correctly rounded: on one tensor a 2-core AMD EPYC and an emulated Intel Haswell (``qemu-x86_64 -cpu Haswell``,
both AVX2) disagree by one ulp in 15-17 % of ``sqrt``'s elements, whatever ``MKL_CBWR`` says (docs/reproducibility.md).
numpy's float ``sqrt`` is the IEEE operation, correctly rounded by definition; numpy's ``log`` is its own SIMD loop,
pinned to the AVX2 one by ``ffsr.kernels``. Training uses these wherever a value decides the model: Adam's
denominator (``ffsr.learn.optim``), the RMSE a loss or early stopping reads, the logged ``log`` early stopping
watches.
"""
from __future__ import annotations

import numpy as np
import torch


def _numpy_of(op, x: torch.Tensor) -> torch.Tensor:
    """numpy's ``op`` of a CPU tensor's values, as a tensor (a 0-d one for a 0-d tensor)."""
    return torch.from_numpy(np.asarray(op(x.detach().contiguous().numpy())))


class _Sqrt(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x):
        y = _numpy_of(np.sqrt, x)
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx, grad):
        (y,) = ctx.saved_tensors
        return grad / (2 * y)


def sqrt(x: torch.Tensor) -> torch.Tensor:
    """The correctly rounded square root of a CPU float tensor; differentiable (d sqrt(x) = dx / (2 sqrt(x)))."""
    return _Sqrt.apply(x)


def log(x: torch.Tensor) -> torch.Tensor:
    """numpy's logarithm of a CPU float tensor, for values that are read, not differentiated (a logged metric)."""
    return _numpy_of(np.log, x)


class _Linear(torch.autograd.Function):
    """y = x W' + b and its gradients, every product by numpy's OpenBLAS (``ffsr.kernels`` pins its Haswell kernels:
    the same code on any AVX2 CPU; training sets its thread count, ``blas_threads``), the bias gradient by numpy's
    pairwise sum."""

    @staticmethod
    def forward(ctx, x, weight, bias):
        x2 = x.detach().reshape(-1, weight.shape[1]).contiguous().numpy()
        w = weight.detach().numpy()
        y = x2 @ w.T
        if bias is not None:
            y += bias.detach().numpy()
        ctx.save_for_backward(x, weight)
        ctx.has_bias = bias is not None
        return torch.from_numpy(y).view(*x.shape[:-1], weight.shape[0])

    @staticmethod
    def backward(ctx, grad):
        x, weight = ctx.saved_tensors
        g = grad.detach().reshape(-1, weight.shape[0]).contiguous().numpy()
        x2 = x.detach().reshape(-1, weight.shape[1]).contiguous().numpy()
        w = weight.detach().numpy()
        gx = torch.from_numpy(g @ w).view(x.shape) if ctx.needs_input_grad[0] else None
        gw = torch.from_numpy(g.T @ x2) if ctx.needs_input_grad[1] else None
        gb = torch.from_numpy(np.asarray(g.sum(axis=0))) if ctx.has_bias and ctx.needs_input_grad[2] else None
        return gx, gw, gb


class Linear(torch.nn.Linear):
    """``torch.nn.Linear`` (the same parameters and state) whose products are numpy's OpenBLAS, not MKL: MKL picks
    its code by the CPU's vendor, whatever ``MKL_CBWR`` asks for (on an AMD CPU every branch but ``COMPATIBLE`` gives
    the same bits, and not an Intel CPU's), and ``COMPATIBLE`` costs a DEN's training step 2.1x."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return _Linear.apply(x, self.weight, self.bias)


def matvec(m: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """m (..., i, j) times v (..., j) -> (..., i) by elementwise products and a sum (no BLAS: the same bits on every
    CPU the kernels are pinned for), differentiable."""
    return (m * v.unsqueeze(-2)).sum(-1)
