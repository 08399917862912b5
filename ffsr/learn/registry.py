"""Every learned model a controller can run on, declared once: its name, kind, label, and how it loads.

Names: ``dkn_d<d>`` (the DKN of ``train_dkn dkn.d=<d>``) and its variants ``dkn_d<d>_<tag>``
(``ffsr.config.DKNSettings.name``: ``_multistep`` trained on the multi-step state objective, ``_bz`` with a
state-dependent input matrix, conf/dkn/); ``linear`` (the
no-lifting least squares x+ = A x + B u on the training split, Table 4's reference row); ``edmdc_poly<k>``
and ``edmdc_rbf<n>`` (EDMDc with a fixed dictionary, fitted on the training split when loaded,
``ffsr.learn.edmd``); ``den_l<l>`` (the DEN of ``train_den den.hidden_layers=<l>``); ``nominal_input`` (no lifting, the nominal robot's
input matrix at the measured state: the closed-loop ablation's model-based upper reference, ``ffsr.learn.nominal``);
``<base>+position:<donor>`` and ``<base>+rate:<donor>`` (base with one block of rows of its CB from donor: the
one-part experiment of docs/seeds.md); and the plug-ins a run
declares (``ffsr.plugins``). ``controller.model`` names a
``lifted`` model (``ffsr.interfaces.LiftedModel``), ``controller.jacobian`` a ``jacobian`` one
(``ffsr.interfaces.JacobianModel``). A trained model of another training seed is ``<name>_seed<k>`` (docs/seeds.md).
The files each model is made from are named by ``ffsr.artifacts``;
``inputs`` lists them (the Monte Carlo store hashes them).

To add a built-in family: one :class:`Family` below. From outside the package: a plug-in returning a
:class:`ModelSpec` (docs/architecture.md, examples/).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Callable, Mapping

from ffsr import artifacts
from ffsr.config import ConfigError

log = logging.getLogger(__name__)
KINDS = ("lifted", "jacobian")


@dataclass(frozen=True)
class ModelSpec:
    """A model's declaration: ``load(out_dir) -> model`` (one-line errors for missing or unreadable inputs),
    ``inputs(out_dir)`` the files it is made from, ``settings`` its settings model (a ``ffsr.schema.Settings``
    class; a plug-in's node is validated against it and reaches ``load`` as the keyword ``settings``; a trained
    built-in's is its training stage's group)."""

    name: str
    kind: str
    label: str
    load: Callable[[Path], object]
    inputs: Callable[[Path], list[Path]]
    settings: type | None = None
    seeded: Callable[[int], "ModelSpec"] | None = None   # a trained model: its spec for another training seed
    takes_robot: bool = False   # ``load(out_dir, robot=...)``: a model made from the nominal robot's parameters
    named_seed: int | None = None   # the training seed its name pins (``<name>_seed<k>``); None: a run's train.seed

    def describe(self) -> dict:
        return {"label": self.label, "kind": self.kind}

    def load_from(self, out: Path, robot=None):
        """The model from ``out`` (and the nominal robot's parameters, for a model made from them)."""
        if not self.takes_robot:
            return self.load(out)
        if robot is None:
            raise ConfigError(f"{self.name} is made from the nominal robot, which this stage does not load")
        return self.load(out, robot=robot)

    def for_seed(self, seed: int) -> "ModelSpec":
        """This model trained with training seed ``seed`` (models/<name>_seed<k>; seed 0: the model's own name); itself
        for a model no training seed decides (a least-squares fit, a plug-in)."""
        return self if self.seeded is None else self.seeded(seed)

    def under_train_seed(self, seed: int, key: str) -> "ModelSpec":
        """The model a run with ``train.seed=seed`` loads for this name: training seed ``seed``'s for a plain trained
        name; the named seed's for ``<name>_seed<k>`` (a ConfigError naming ``key`` when ``seed`` is another seed
        than 0 and k); itself for a model no training seed decides, with a warning when ``seed`` is not 0."""
        if self.named_seed is not None:
            if seed not in (0, self.named_seed):
                raise ConfigError(f"{key}: {self.name} is training seed {self.named_seed}'s model, but train.seed="
                                  f"{seed}; name the model without _seed{self.named_seed} to follow train.seed")
            return self
        if self.seeded is None:
            if seed:
                log.warning("%s: %s has no training seed; train.seed=%d runs it as named", key, self.name, seed)
            return self
        return self.for_seed(seed)


# loaders are module-level functions (partials of them), so a spec pickles into the Monte Carlo workers

def _load_dkn(out: Path, d: int, name: str, producer: str):
    from ffsr.learn.export import load_dkn
    return load_dkn(out, d, name, producer)


def _dkn_inputs(out: Path, name: str) -> list[Path]:
    return [artifacts.model_dir(out, name) / "dkn.npz"]


def _load_den(out: Path, layers: int, seed: int = 0):
    from ffsr.learn.export import load_den
    return load_den(out, layers, seed)


def _den_inputs(out: Path, layers: int, seed: int = 0) -> list[Path]:
    return [artifacts.model_dir(out, artifacts.seeded(artifacts.den_name(layers), seed)) / "den.npz"]


def _seeded(pattern: str, make: Callable, name: str, seed: int) -> "ModelSpec":
    """Family ``make``'s spec of ``name`` for training seed ``seed`` (a name, not a match: a spec pickles)."""
    return make(re.fullmatch(pattern, name), seed)


def _seed_producer(producer: str, seed: int) -> str:
    return f"{producer} train.seed={seed}" if seed else producer


DKN_NAME = r"dkn_d(\d+)(?:_([A-Za-z0-9-]+))?"
DEN_NAME = r"den_l(\d+)"
DKN_VARIANTS = {"multistep": ("multistep", "multi-step objective"), "bz": ("input_network", "B(z) = B + G(theta)"),
                "identity": ("identity", "identity start (A = I, B = 0)")}


def _dkn(m: re.Match, seed: int = 0) -> ModelSpec:
    """The paper's DKN (dkn_d<d>) or a variant (dkn_d<d>_<tag>: ``ffsr.config.DKNSettings.name``), of training seed
    ``seed``."""
    d, tag = int(m.group(1)), m.group(2)
    group, what = DKN_VARIANTS.get(tag, (None, tag))
    producer = f"train_dkn dkn.d={d}" if not tag else (
        f"train_dkn dkn={group} dkn.d={d}" if group else f"train_dkn dkn.d={d} dkn.tag={tag}")
    label = f"DKN d={d}" + (f", {what}" if tag else "")
    if d == 12:
        label = "DMDc on the multi-step loss" if tag == "multistep" else f"no lifting, {what}"
        producer = "train_dkn dkn=dmdc_multistep" if tag == "multistep" else producer
    name = artifacts.seeded(m.group(0), seed)
    label += f", training seed {seed}" if seed else ""
    return ModelSpec(name, "lifted", label, partial(_load_dkn, d=d, name=name, producer=_seed_producer(producer, seed)),
                     partial(_dkn_inputs, name=name), seeded=partial(_seeded, DKN_NAME, _dkn, m.group(0)))


def _load_edmdc(out: Path, kind: str, size: int):
    from ffsr.learn.edmd import EDMDc
    return EDMDc.fit(artifacts.load_dataset(out)[0]["train"], kind, size)


def _edmdc(m: re.Match) -> ModelSpec:
    kind, size = m.group(1), int(m.group(2))
    label = f"EDMDc, monomials to degree {size}" if kind == "poly" else f"EDMDc, {size} Gaussian RBFs"
    return ModelSpec(m.group(0), "lifted", label, partial(_load_edmdc, kind=kind, size=size), _train_split)


def _den(m: re.Match, seed: int = 0) -> ModelSpec:
    layers = int(m.group(1))
    return ModelSpec(artifacts.seeded(artifacts.den_name(layers), seed), "jacobian",
                     f"DEN l={layers}" + (f", training seed {seed}" if seed else ""),
                     partial(_load_den, layers=layers, seed=seed), partial(_den_inputs, layers=layers, seed=seed),
                     seeded=partial(_seeded, DEN_NAME, _den, m.group(0)))


def _fit_linear(out: Path):
    from ffsr.learn.linear import LinearModel
    return LinearModel.fit(artifacts.load_dataset(out)[0]["train"])


def _train_split(out: Path) -> list[Path]:
    return [artifacts.dataset_dir(out) / "train.parquet"]


LINEAR = ModelSpec("linear", "lifted", "no lifting (least squares)", _fit_linear, _train_split)


def _nominal_input(out: Path, robot):
    from ffsr.data import THETA, control_period
    from ffsr.learn.nominal import NominalInputModel

    train = artifacts.load_dataset(out)[0]["train"]
    return NominalInputModel(robot, control_period(train), train[THETA].to_numpy(float).mean(0))


NOMINAL_INPUT = ModelSpec("nominal_input", "lifted", "the nominal robot's input matrix at the measured state",
                          _nominal_input, _train_split, takes_robot=True)


def _no_inputs(out: Path) -> list[Path]:
    return []


def _nominal_jacobian(out: Path, robot):
    from ffsr.learn.nominal import NominalJacobian

    return NominalJacobian(robot)


NOMINAL_JACOBIAN = ModelSpec("nominal_jacobian", "jacobian", "the nominal robot's generalized Jacobian (eq. 12)",
                             _nominal_jacobian, _no_inputs, takes_robot=True)


SPLICE_NAME = r"([^+:]+)\+(position|rate):([^+:]+)"


def _load_spliced(out: Path, base: ModelSpec, part: str, donor: ModelSpec):
    """``base`` with the ``part`` rows of its input-to-state block CB taken from ``donor``'s, all else its own."""
    import dataclasses

    import numpy as np

    def constant(spec: ModelSpec):
        model = None if spec.takes_robot else spec.load(out)
        if model is None or model.state_dependent_input or not dataclasses.is_dataclass(model):
            raise ConfigError(f"{spec.name}: a spliced model needs a constant input matrix of a model ffsr exports")
        return model

    b, d = constant(base), constant(donor)
    rows = slice(0, 6) if part == "position" else slice(6, 12)
    B = np.array(b.B, copy=True)
    B[rows] = (d.C @ d.B)[rows]
    return dataclasses.replace(b, B=B)


def _spliced(m: re.Match, seed: int = 0) -> ModelSpec:
    """``<base>+<part>:<donor>``: the one-part experiment (docs/seeds.md), base's CB with donor's position or rate
    rows; a training seed applies to each part whose name pins none (``dkn_d30_seed1`` stays seed 1's)."""
    def of_seed(name: str) -> ModelSpec:
        spec = resolve(name, "lifted")
        return spec if spec.named_seed is not None else spec.for_seed(seed)

    base, part, donor = of_seed(m.group(1)), m.group(2), of_seed(m.group(3))
    name = f"{base.name}+{part}:{donor.name}"
    return ModelSpec(name, "lifted", f"{base.label} with the {part} rows of CB from {donor.label}",
                     partial(_load_spliced, base=base, part=part, donor=donor),
                     partial(_spliced_inputs, base=base, donor=donor),
                     seeded=partial(_seeded, SPLICE_NAME, _spliced, m.group(0)))


def _spliced_inputs(out: Path, base: ModelSpec, donor: ModelSpec) -> list[Path]:
    return [*base.inputs(out), *donor.inputs(out)]


@dataclass(frozen=True)
class Family:
    """Built-in names matching ``pattern``, e.g. ``den_l(\\d+)``; ``make`` builds the spec from the match;
    ``example`` for messages."""

    pattern: str
    example: str
    make: Callable[[re.Match], ModelSpec]


FAMILIES: tuple[Family, ...] = (
    Family(DKN_NAME, "dkn_d<d>[_<tag>]", _dkn),
    Family(r"edmdc_(poly|rbf)([1-9]\d*)", "edmdc_poly<k>|edmdc_rbf<n>", _edmdc),
    Family(DEN_NAME, "den_l<l>", _den),
    Family(SPLICE_NAME, "<model>+position|rate:<model>", _spliced),
)
FIXED: tuple[ModelSpec, ...] = (LINEAR, NOMINAL_INPUT, NOMINAL_JACOBIAN)


def choices(plugins: Mapping[str, ModelSpec] | None = None) -> list[str]:
    return [f.example for f in FAMILIES] + [s.name for s in FIXED] + list(plugins or {})


def resolve(name: str, kind: str, plugins: Mapping[str, ModelSpec] | None = None,
            key: str = "controller.model") -> ModelSpec:
    """The spec of model ``name`` (``<name>_seed<k>``: that model of training seed k); a ConfigError naming ``key`` for
    an unknown name, a model of another kind, or a seed of a model no training seed decides."""
    seeded = None if re.fullmatch(SPLICE_NAME, name) else re.fullmatch(r"(.+)_seed(\d+)", name)
    if seeded and int(seeded.group(2)) == 0:
        raise ConfigError(f"{key}: training seed 0 is the model's own name, {seeded.group(1)} (not {name})")
    if seeded:
        base = resolve(seeded.group(1), kind, plugins, key)
        if base.seeded is None:
            raise ConfigError(f"{key}: {seeded.group(1)} is not trained, so it has no training seed ({name})")
        return replace(base.for_seed(int(seeded.group(2))), named_seed=int(seeded.group(2)))
    spec = (plugins or {}).get(name) or next((s for s in FIXED if s.name == name), None)
    if spec is None:
        for fam in FAMILIES:
            m = re.fullmatch(fam.pattern, name)
            if m:
                spec = fam.make(m)
                break
    if spec is None:
        raise ConfigError(f"{key}: unknown model {name!r} (choose: {', '.join(choices(plugins))})")
    if spec.kind != kind:
        raise ConfigError(f"{key}: {name} is a {spec.kind} model; a {kind} model is needed here")
    return spec
