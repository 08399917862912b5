"""The training's CPU-independent arithmetic (``ffsr.learn.exact``, ``ffsr.learn.optim``) against torch's own: the
same values (to rounding) and gradients, Adam and AdamW step for step, and a square root that is correctly
rounded."""
import numpy as np
import pytest
import torch

from ffsr.learn import exact
from ffsr.learn.optim import Adam


def test_the_square_root_is_correctly_rounded():
    x = torch.rand(100_000) * 10
    ours = exact.sqrt(x).numpy()
    assert np.array_equal(ours, np.sqrt(x.numpy()))
    assert np.array_equal(ours, np.sqrt(x.numpy().astype(np.float64)).astype(np.float32))   # double, then rounded
    assert exact.sqrt(torch.tensor(4.0)).item() == 2.0                                      # a 0-d tensor too


def test_the_square_root_and_the_products_have_torchs_gradients():
    x = (torch.rand(6, dtype=torch.float64) + 0.1).requires_grad_()
    assert torch.autograd.gradcheck(exact.sqrt, (x,))
    lin = exact.Linear(5, 3).double()
    inp = torch.randn(4, 2, 5, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a, w, b: exact._Linear.apply(a, w, b), (inp, lin.weight, lin.bias))
    assert torch.allclose(lin(inp), torch.nn.functional.linear(inp, lin.weight, lin.bias), rtol=1e-12)
    no_bias = exact.Linear(5, 3, bias=False).double()
    assert torch.autograd.gradcheck(lambda a, w: exact._Linear.apply(a, w, None), (inp, no_bias.weight))
    m = torch.randn(4, 3, 6, dtype=torch.float64, requires_grad=True)
    v = torch.randn(4, 6, dtype=torch.float64, requires_grad=True)
    assert torch.allclose(exact.matvec(m, v), torch.einsum("bij,bj->bi", m, v), rtol=1e-12)
    assert torch.autograd.gradcheck(exact.matvec, (m, v))


def test_a_linear_layer_keeps_torchs_parameters_and_state():
    torch.manual_seed(0)
    ours = exact.Linear(4, 3)
    torch.manual_seed(0)
    theirs = torch.nn.Linear(4, 3)
    assert isinstance(ours, torch.nn.Linear) and ours.state_dict().keys() == theirs.state_dict().keys()
    assert all(torch.equal(a, b) for a, b in zip(ours.state_dict().values(), theirs.state_dict().values()))


@pytest.mark.parametrize("weight_decay", [0.0, 0.01])
def test_adam_is_torchs_step_for_step_but_its_square_root(monkeypatch, weight_decay):
    """With torch's Tensor.sqrt made correctly rounded too, torch's Adam (AdamW with a weight decay) and ours give the
    same parameters and state, bit for bit, over 30 steps of a small regression."""
    def run(make):
        torch.manual_seed(0)
        net = torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.ELU(), torch.nn.Linear(16, 3))
        opt = make(net.parameters())
        x, y = torch.randn(64, 6), torch.randn(64, 3)
        for _ in range(30):
            opt.zero_grad()
            ((net(x) - y) ** 2).mean().backward()
            opt.step()
        return [p.detach().clone() for p in net.parameters()], opt

    ours, opt = run(lambda p: Adam(p, lr=1e-2, weight_decay=weight_decay, decoupled=weight_decay > 0))
    monkeypatch.setattr(torch.Tensor, "sqrt", lambda t: exact.sqrt(t))
    torch_opt = torch.optim.AdamW if weight_decay else torch.optim.Adam
    theirs, ref = run(lambda p: torch_opt(p, lr=1e-2, weight_decay=weight_decay, foreach=False))
    assert all(torch.equal(a, b) for a, b in zip(ours, theirs))
    for a, b in zip(opt.state.values(), ref.state.values()):
        assert torch.equal(a["exp_avg_sq"], b["exp_avg_sq"]) and float(a["step"]) == float(b["step"]) == 30
