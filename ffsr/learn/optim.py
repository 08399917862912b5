"""Adam and AdamW with a correctly rounded square root (``ffsr.learn.exact.sqrt``), so that a training step is the
same bits on every CPU: torch's CPU ``sqrt``, Adam's denominator, is MKL's vector math, which picks its code by the
CPU (``ffsr.learn.exact``). That is the one difference from ``torch.optim.Adam``'s single-tensor step, which is
otherwise followed operation by operation (tests/test_exact.py checks the two against each other).
"""
from __future__ import annotations

import torch

from ffsr.learn.exact import sqrt as exact_sqrt


class Adam(torch.optim.Optimizer):
    """``torch.optim.Adam`` (``decoupled`` False) or ``torch.optim.AdamW`` (True) on CPU tensors, without amsgrad,
    maximize or a capturable step; the second moment's square root correctly rounded."""

    def __init__(self, params, lr: float = 1e-3, betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8,
                 weight_decay: float = 0.0, decoupled: bool = False):
        super().__init__(params, {"lr": lr, "betas": betas, "eps": eps, "weight_decay": weight_decay,
                                  "decoupled": decoupled})

    @torch.no_grad()
    def step(self, closure=None):
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        for group in self.param_groups:
            lr, (beta1, beta2), eps, wd = group["lr"], group["betas"], group["eps"], group["weight_decay"]
            for p in group["params"]:
                if p.grad is None:
                    continue
                grad = p.grad
                state = self.state[p]
                if not state:
                    state["step"] = torch.tensor(0.0)
                    state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                    state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                exp_avg, exp_avg_sq, step_t = state["exp_avg"], state["exp_avg_sq"], state["step"]
                step_t += 1
                if wd != 0:
                    if group["decoupled"]:
                        p.mul_(1 - lr * wd)
                    else:
                        grad = grad.add(p, alpha=wd)
                exp_avg.lerp_(grad, 1 - beta1)
                exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
                step = step_t.item()
                bias_correction1 = 1 - beta1 ** step
                bias_correction2 = 1 - beta2 ** step
                step_size = lr / bias_correction1
                bias_correction2_sqrt = bias_correction2 ** 0.5
                denom = (exact_sqrt(exp_avg_sq) / bias_correction2_sqrt).add_(eps)
                p.addcdiv_(exp_avg, denom, value=-step_size)
        return loss
