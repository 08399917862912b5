"""One config schema: frozen pydantic models (``ffsr.schema``) shaped exactly like the yaml groups in ``conf/``.

Every field says its unit and its allowed range or shape; pydantic checks them, so ``PlantSettings(dt=-1, ...)``
fails as surely as ``sim.dt=-1`` on the command line, with the same one line (``ConfigError``:
``sim.dt: must lie in (0, inf) [s], got -1.0``). :func:`load` builds a settings tree from a plain mapping (a
resolved Hydra node). Defaults live only in ``conf/``: no field here has one. ``docs/config.md`` is generated
from this schema and the composed conf/ (``python tools/config_doc.py``).

Cross-field checks of one group go in ``check()``. Each controller's own settings live in its module and are
composed into the controller node by ``ffsr.control.registry``; this module holds the groups they share.
"""
from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from ffsr.inertia import inertia_problem
from ffsr.schema import Array, Bool, ConfigError, Int, Real, Settings, array, ints, load, param, search

__all__ = ["ConfigError", "Settings", "load"]


def _check_intervals(s: Settings, *names: str) -> None:
    """Each field of ``names`` is a [low, high] range."""
    for name in names:
        lo, hi = getattr(s, name)
        if lo > hi:
            raise ConfigError(f"{s.key(name)}: expected [low, high] with low <= high, got [{lo:g}, {hi:g}]")


def _check_shard(s: Settings, name: str) -> None:
    if s.shard >= s.num_shards:
        raise ConfigError(f"{s.key('shard')}: must lie in [-1, {s.num_shards - 1}] "
                          f"({name}.num_shards={s.num_shards}), got {s.shard}")


def _check_window(s: Settings, name: str) -> None:
    if s.success_window > s.duration:
        raise ConfigError(f"{s.key('success_window')}: must lie in (0, {s.duration:g}] [s] "
                          f"({name}.duration), got {s.success_window:g}")


def _check_inertia(key: str, I6: np.ndarray) -> None:
    problem = inertia_problem(I6)
    if problem:
        raise ConfigError(f"{key}: {problem}")


# ----------------------------------------------------------------------------------------------
# stage keys (conf/stage.yaml)
# ----------------------------------------------------------------------------------------------

class StageSettings(Settings):
    """Keys every stage takes (the config root)."""

    SHARES_NODE: ClassVar[bool] = True
    out_dir: str = param(doc="every input is read from and every output written under this folder")
    seed: Int = param(ge=0, doc="seed of every random draw of the stage")


class TrainModeSettings(Settings):
    """What a training stage does."""

    SHARES_NODE: ClassVar[bool] = True
    mode: Literal["train", "evaluate"] = param(doc="train, or recompute the test metrics from model.ckpt and "
                                                   "write nothing")


class TrainSeedSettings(Settings):
    """Training seeds (docs/seeds.md). Seed 0 is the pipeline's own models (train_den, train_dkn); every seed of
    ``seeds`` trains the rows below again (models/<name>_seed<k>) and the closed-loop stages run on them
    (out_dir/seeds/seed<k>/); the tables and the claims count all S = 1 + len(seeds)."""

    KEY: ClassVar[str] = "train"
    seed: Int = param(ge=0, doc="this run's training seed: what a training stage trains, whose models a closed-loop "
                                "stage runs on")
    seeds: ints(0) = param(doc="the training seeds beside 0 that the tables and the claims count")
    den_layers: ints(1) = param(doc="the DEN rows (den.hidden_layers) trained for every seed of seeds")
    dkn_dims: ints(1) = param(doc="the DKN rows (dkn.d: the paper's DKN and its multi-step variant) trained for "
                                  "every seed of seeds")

    def check(self) -> None:
        if 0 in self.seeds:
            raise ConfigError(f"{self.key('seeds')}: 0 is the pipeline's own models and always counted; list the "
                              f"other seeds, got {list(self.seeds)}")
        if len(set(self.seeds)) != len(self.seeds):
            twice = sorted({k for k in self.seeds if self.seeds.count(k) > 1})
            raise ConfigError(f"{self.key('seeds')}: seed {twice[0]} repeated in {list(self.seeds)}")

    @property
    def all(self) -> tuple[int, ...]:
        """Every counted seed, 0 first."""
        return (0, *self.seeds)


class BenchmarkSettings(Settings):
    """`python -m pipelines.benchmark`: what it measures and how long."""

    SHARES_NODE: ClassVar[bool] = True
    what: Literal["sim", "learn", "train", "control", "loop"] = param(doc="which benchmark")
    seconds: Real = param("s", gt=0, doc="simulated time per measurement")
    batches: ints(1) = param(doc="batch sizes to time")
    epochs: Int = param(ge=1, doc="training epochs per data-loading variant")
    steps: Int = param(ge=1, doc="control steps per controller (control, loop)")
    repeats: Int = param(ge=1, doc="clean episodes per controller and backend, interleaved; their medians are "
                                   "printed (loop)")
    models: tuple[str, ...] = param(doc="lifted models timed per call (learn) and run by both MPCs beside "
                                        "controller.model (control), from out_dir")

    def check(self) -> None:
        if not self.batches:
            raise ConfigError(f"{self.key('batches')}: need at least one batch size >= 1")


class VerifySettings(Settings):
    """`python -m pipelines.verify`: this workspace's outputs against dvc.lock and the committed reference numbers."""

    KEY: ClassVar[str] = "verify"
    root: str = param(doc="the DVC project whose dvc.lock and workspace are compared ('.': this checkout)")
    reference: str = param(doc="the folder of committed reference numbers, one JSON per stage (relative to root)")
    refresh: Bool = param(doc="write the reference of this workspace instead of checking it (its outputs must equal "
                              "dvc.lock's)")


class CheckSettings(Settings):
    """`python -m pipelines.check`: a short slice of the chain rerun into a scratch folder and compared with the
    committed run (docs/reproducibility.md)."""

    KEY: ClassVar[str] = "check"
    stages: tuple[str, ...] = param(doc="the stages of dvc.yaml rerun, in order (each reads what the previous wrote)")
    scratch: str = param(doc="the scratch folder: its outputs/ replaces out_dir (emptied first)")
    prefix: str = param(doc="a command put before every stage's interpreter (an emulator: 'qemu-x86_64 -cpu "
                            "Haswell'); '' = none")

    def check(self) -> None:
        if not self.stages:
            raise ConfigError(f"{self.key('stages')}: need at least one stage")


# ----------------------------------------------------------------------------------------------
# robot (conf/robot/ffsr6.yaml): Table 2
# ----------------------------------------------------------------------------------------------

class BaseParams(Settings):
    """The base satellite (Table 2, column B_0)."""

    KEY: ClassVar[str] = "robot.base"
    mass: Real = param("kg", gt=0)
    inertia: Array = array("kg m^2", shape=(6,), doc="[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the CM, base frame")
    mount: Array = array("m", shape=(3,), doc="b0: joint 1 position from the base CM, base frame")

    def check(self) -> None:
        _check_inertia(self.key("inertia"), self.inertia)


class LinkParams(Settings):
    """The six links (Table 2, columns J_1..J_6)."""

    KEY: ClassVar[str] = "robot.links"
    mass: Array = array("kg", shape=(6,), gt=0)
    inertia: Array = array("kg m^2", shape=(6, 6), doc="per link, about its CM in DH frame i")
    com: Array = array("m", shape=(6, 3), doc="b_i: CM of link i in standard-DH frame i")

    def check(self) -> None:
        for i in range(6):
            _check_inertia(f"{self.key('inertia')}[{i}]", self.inertia[i])


class DHParams(Settings):
    """Standard Denavit-Hartenberg parameters (Table 2)."""

    KEY: ClassVar[str] = "robot.dh"
    d: Array = array("m", shape=(6,))
    alpha: Array = array("rad", shape=(6,))
    a: Array = array("m", shape=(6,))
    theta_offset: Array = array("rad", shape=(6,))


class RobotParams(Settings):
    """Table 2 of the paper, SI units (docs/robot.md). Its physics (masses, scalings, reach) is ffsr/robot.py."""

    KEY: ClassVar[str] = "robot"
    name: str = param()
    base: BaseParams = param()
    links: LinkParams = param()
    dh: DHParams = param()


# ----------------------------------------------------------------------------------------------
# plant (conf/plant/default.yaml, at package sim): what every closed loop needs
# ----------------------------------------------------------------------------------------------

class MismatchSettings(Settings):
    """The plant's parameter uncertainty against the nominal robot (paper section 6.3: 20 %)."""

    KEY: ClassVar[str] = "sim.mismatch"
    mass_scale: Real = param(gt=0, doc="plant masses = nominal x scale")
    inertia_scale: Real = param(gt=0, doc="plant inertias = nominal x scale")


class DisturbanceSettings(Settings):
    """The joint disturbance of paper section 6.3."""

    KEY: ClassVar[str] = "sim.disturbance"
    enabled: Bool = param(doc="add Delta_m(t) on every joint")
    amplitude: Real = param("N m", ge=0, doc="Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t))")
    phase: Real = param("s", ge=0, doc="time shift: the plant at time t feels Delta_m(t + phase)")


class PlantSettings(Settings):
    """The ground-truth plant: integration, torque hold and limit, perturbations, start configuration."""

    KEY: ClassVar[str] = "sim"
    SHARES_NODE: ClassVar[bool] = True
    dt: Real = param("s", gt=0, doc="control period, zero-order hold of the torque")
    substeps: Int = param(ge=1, doc="RK4 (Munthe-Kaas) steps per control period")
    torque_limit: Real = param("N m", gt=0, doc="|u| saturation per joint")
    theta0: Array = array("rad", shape=(6,), doc="initial joint angles (at rest, zero momentum)")
    mismatch: MismatchSettings = param()
    disturbance: DisturbanceSettings = param()


# ----------------------------------------------------------------------------------------------
# data generation (conf/sim/default.yaml, at package sim)
# ----------------------------------------------------------------------------------------------

class ExcitationSettings(Settings):
    """The random-rate reference of paper section 4 and how its runs are spread over processes."""

    KEY: ClassVar[str] = "sim.excitation"
    dtheta_max: Array = array("rad/s", shape=(6,), ge=0, doc="desired joint rates ~ U(-max, max)")
    redraw_interval: Real = param("s", gt=0, doc="new desired rates every ..., half-cosine blended")
    theta_range: Array = array("rad", shape=(6,), gt=0, doc="workspace box half-width around sim.theta0")
    batch: Int = param(ge=1, doc="trajectories integrated together in one process")
    workers: Int = param(ge=0, doc="processes; 0 = one per core")


class VelocityLoopSettings(Settings):
    """The proportional-like controller that tracks the random rates (paper section 4)."""

    KEY: ClassVar[str] = "sim.velocity_loop"
    time_constant: Real = param("s", gt=0, doc="closed-loop time constant; gain = H*(theta) / time_constant")


class DataGenSettings(Settings):
    """The random-motion data of paper section 4 (stage simulate): how many runs, how long, how excited."""

    KEY: ClassVar[str] = "sim"
    SHARES_NODE: ClassVar[bool] = True
    num_trajectories: Int = param(ge=1, doc="random-motion runs")
    steps: Int = param(ge=2, doc="control steps per run")
    excitation: ExcitationSettings = param()
    velocity_loop: VelocityLoopSettings = param()


# ----------------------------------------------------------------------------------------------
# dataset, recordings
# ----------------------------------------------------------------------------------------------

class DatasetSettings(Settings):
    """Split by whole trajectories (default), or by windows of ``window`` steps cut from them."""

    KEY: ClassVar[str] = "dataset"
    source: str = param(doc="trajectory parquet to split (data/TRAJECTORY_COLUMNS schema, e.g. a real robot's "
                            "logs); empty = out_dir/sim/trajectories.parquet")
    split: Literal["trajectory", "window"] = param(doc="unit shuffled into train/val/test: whole trajectories, "
                                                       "or windows of them")
    window: Int = param("steps", ge=2, doc="split=window: length of the windows cut from each trajectory")
    val_fraction: Real = param(ge=0, lt=1, doc="of the split units")
    test_fraction: Real = param(ge=0, lt=1, doc="of the split units")

    def check(self) -> None:
        if self.val_fraction + self.test_fraction >= 1.0:
            raise ConfigError(f"dataset.val_fraction + dataset.test_fraction: must be < 1, got "
                              f"{self.val_fraction + self.test_fraction}")


class RecordSettings(Settings):
    """Rerun recordings (docs: the README's rerun commands)."""

    KEY: ClassVar[str] = "record"
    enabled: Bool = param(doc="write rerun recordings")
    trajectories: ints(0) = param(doc="which simulated trajectories get a recording")
    every: Int = param(ge=1, doc="log the 3-D robot every ... control steps")


# ----------------------------------------------------------------------------------------------
# learning (conf/den/default.yaml, conf/dkn/default.yaml)
# ----------------------------------------------------------------------------------------------

class TrainSettings(Settings):
    """Optimisation budget shared by DEN and DKN training (flat in each group's yaml)."""

    max_epochs: Int = param(ge=1)
    patience: Int = param(ge=1, doc="epochs without val/loss improvement before stopping")
    batch_size: Int = param(ge=1, doc="samples per step")
    lr: Real = param(gt=0, doc="Adam learning rate")
    min_delta: Real = param(ge=0, doc="smallest relative val improvement that resets patience")
    threads: Int = param(ge=0, doc="torch threads; 0 = the cores divided among the jobs running at once")
    blas_threads: Int = param(ge=1, doc="OpenBLAS threads of the network's products (ffsr/learn/exact.py): how a "
                                        "product is split is part of its bits, so a fixed count, not the machine's")
    weight_decay: Real = param(ge=0, doc="AdamW decoupled weight decay; 0 = plain Adam, as the paper")


class DENSettings(TrainSettings):
    """Deep estimation network (eq. 15): [Q (4), theta (6)] -> Psi (3 x 6) [m/rad]."""

    KEY: ClassVar[str] = "den"
    hidden_layers: Int = param(ge=1, doc="l, ELU layers of `width` neurons")
    width: Int = param(ge=1, doc="neurons per hidden layer")


class DKNSettings(TrainSettings):
    """Deep Koopman network (eqs. 17-19): z = [x; Phi(x)] of dimension d, z+ = A z + B(z) u, x = C z
    (ffsr/learn/dkn.py); the paper's model with the defaults, other objectives and an input network beside."""

    KEY: ClassVar[str] = "dkn"
    d: Int = param(ge=12, doc="lifted dimension; 12 = no lifting (no encoder)")
    blocks: Int = param(ge=1, doc="residual blocks of the encoder")
    width: Int = param(ge=1, doc="neurons per layer")
    activation: Literal["relu", "silu", "tanh"] = param(doc="the encoder's activation (eq. 17: ReLU)")
    horizon: Int = param(ge=1, doc="S, prediction steps in the loss")
    objective: Literal["paper", "state", "relative"] = param(
        doc="eq. 19 as printed, the predicted state only, or eq. 19 with a scale-free lifted term")
    discount: Real = param(gt=0, le=1, doc="state objective: weight gamma^(i-1) of predicted step i")
    alpha1: Real = param(ge=0, doc="weight of the lifted-space term of eq. 19")
    alpha2: Real = param(ge=0, doc="weight of the state term of eq. 19")
    init: Literal["identity", "dmdc"] = param(doc="x-block of A and B at the start: I and 0, or the DMDc fit")
    input_rows: Literal["unit", "dmdc"] = param(
        doc="units of B's trained entries: as the scaled x (unit), or each x-row of B in the RMS of the DMDc fit's row, "
            "so that one Adam step moves every row by the same share of its size (docs/learning.md)")
    input: Literal["constant", "network"] = param(doc="input matrix: the paper's constant B, or B + G(theta)")
    input_width: Int = param(ge=1, doc="neurons per layer of G (input=network)")
    schedule: Literal["constant", "cosine"] = param(doc="learning rate over the epochs")
    monitor: Literal["loss", "rmse"] = param(doc="early stopping and the kept checkpoint: the validation loss, or "
                                                 "the validation multi-step RMSE of x (Table 4's metric over the "
                                                 "loss horizon)")
    tag: str = param(doc="the variant's name: models/dkn_d<d>_<tag> ('' = the paper's models/dkn_d<d>)")
    eval_steps: Int = param(ge=1, doc="prediction length of the test metric (Table 4: 10)")

    @property
    def name(self) -> str:
        """The model's registry name and folder: dkn_d<d>, or dkn_d<d>_<tag> for a variant."""
        return f"dkn_d{self.d}_{self.tag}" if self.tag else f"dkn_d{self.d}"

    def check(self) -> None:
        if self.tag and not self.tag.replace("-", "").isalnum():
            raise ConfigError(f"{self.key('tag')}: letters, digits and '-' only, got {self.tag!r}")
        if not self.tag and (self.objective != "paper" or self.input != "constant" or self.init != "dmdc"
                             or self.input_rows != "dmdc"):
            raise ConfigError(f"{self.key('tag')}: a DKN other than the paper's needs a name, so that it does not "
                              f"replace models/dkn_d{self.d} (e.g. dkn.tag=multistep; conf/dkn/*.yaml set one)")
        if self.objective != "state" and self.d == 12:
            raise ConfigError(f"{self.key('objective')}: d = 12 has no lifted term; use dkn.objective=state")


class PredictionSettings(Settings):
    """Every model's open-loop prediction error against the horizon (stage `prediction`)."""

    KEY: ClassVar[str] = "prediction"
    models: tuple[str, ...] = param(doc="lifted models (ffsr/learn/registry.py names, or plug-ins) to evaluate")
    horizons: ints(1) = param(doc="prediction lengths of the table; the longest also gives the curve")
    split: Literal["test", "val"] = param(doc="held-out trajectories to evaluate on")

    def check(self) -> None:
        if not self.models:
            raise ConfigError(f"{self.key('models')}: need at least one model")
        if not self.horizons:
            raise ConfigError(f"{self.key('horizons')}: need at least one horizon")


# ----------------------------------------------------------------------------------------------
# tables and the report (conf/tables/default.yaml)
# ----------------------------------------------------------------------------------------------

Positive = Annotated[Real, Field(gt=0)]


class PaperCaseTable(Settings):
    """A closed-loop table of the paper (Tables 5, 6), one value per paper column: TFO-MPC, DK-MPC, DK-FOSMC,
    Exp-CTFOSMC (a controller's ``paper_column`` in ffsr/control/registry.py indexes these)."""

    rmse: Array = array("m", shape=(4,), gt=0)
    itse: Array = array(shape=(4,), gt=0)
    isci: Array = array("N^2 m^2", shape=(4,), gt=0)


class TablesSettings(Settings):
    """The tables stage: which models to collect, the paper's values, the report's test levels."""

    KEY: ClassVar[str] = "tables"
    den_layers: ints(1) = param(doc="l of the DEN models to collect")
    dkn_dims: ints(13) = param(doc="d of the DKN models to collect")
    paper_table3: dict[int, Positive] = param("m", doc="the paper's one-step RMSE of p_e")
    paper_table4: dict[int, Positive] = param(doc="the paper's ten-step RMSE of x")
    dkn_second: str = param(doc="Table 4's second column: the DKN variants dkn_d<d>_<tag> of this tag ('' = none)")
    flat_tolerance: Real = param(gt=0, doc="relative change below which the DKN curve is flat")
    significance: Real = param(gt=0, lt=1, doc="every paired test of the report rejects equality below this p")
    cases: ints(1) = param(doc="which control cases get a table (Table 5 = case 1, 6 = case 2)")
    case_variants: tuple[str, ...] = param(doc="declared variants of each case collected where they ran "
                                               "(control/case<n>_<variant>): another table and a reading of the claims")
    model_readings: tuple[str, ...] = param(doc="lifted models that are another reading of the paper's DKN "
                                                "(readings.models): every claim is tested again with every "
                                                "controller on each")
    success_readings: tuple[Positive, ...] = param("m", doc="success thresholds the Monte Carlo claims are tested "
                                                            "at besides mc.success_tolerance (readings of the verdict)")
    paper_table5: PaperCaseTable = param(doc="case 1, the fixed point")
    paper_table6: PaperCaseTable = param(doc="case 2, the circle")

    def check(self) -> None:
        for key, wanted, table in (("paper_table3", self.den_layers, self.paper_table3),
                                   ("paper_table4", self.dkn_dims, self.paper_table4)):
            missing = [k for k in wanted if k not in table]
            if missing:
                raise ConfigError(f"{self.key(key)}: no paper value for {missing}")
        unknown = [c for c in self.cases if c not in (1, 2)]
        if unknown:
            raise ConfigError(f"{self.key('cases')}: the paper has cases 1 and 2 (Tables 5, 6), got {unknown}")


# ----------------------------------------------------------------------------------------------
# control (conf/controller/, conf/case/): paper sections 4.3, 6.3, 6.4. The sub-groups several constructors
# share; each controller's own group is in its module (ffsr.control.registry composes the node).
# ----------------------------------------------------------------------------------------------

class ControllerGroup(Settings):
    """A sub-group of the controller node: its keys sit flat in ``controller`` (the keys users script), and
    each constructor receives the sub-groups it reads, whole."""

    KEY: ClassVar[str] = "controller"


class JointReferenceSettings(ControllerGroup):
    """The reference layer of eqs. 22-23, shared by the four controllers."""

    kp: Real = param("1/s", gt=0, doc="k_p of eq. 22", tune=search(0.25, 4.0, log=True))


class MPCSettings(ControllerGroup):
    """The lifted-linear MPC of eqs. 26-28 and 30 (TFO-MPC and DK-MPC). Diagonal weights per component of
    x = [theta (6), dtheta (6)] or of u (6)."""

    horizon: Int = param(ge=1, doc="N_p, prediction steps")
    Qz: Array = array(shape=(12,), ge=0, doc="diagonal of the stage weight Q_z (eq. 26)")
    terminal_scale: Real = param(ge=0, doc="Q_N = terminal_scale Q_z (eq. 27)", tune=search(1.0, 100.0, log=True))
    R: Array = array(shape=(6,), gt=0, doc="diagonal of the input weight R", tune=search(0.01, 100.0, log=True))
    qp_solver: Literal["osqp", "daqp"] = param(doc="QP backend")
    osqp_eps: Real = param(gt=0, le=1e-3, doc="OSQP absolute and relative tolerance")
    qp_max_iter: Int = param(ge=1, doc="iteration limit of the QP backend")


class FractionalSettings(ControllerGroup):
    """The TFO variable's fractional term xi D^(alpha-1)[e]^lambda (eqs. 25, 31, 32), shared by TFO-MPC and
    the two sliding-mode laws ("all other hyperparameters identical")."""

    alpha: Real = param(gt=0, doc="order alpha of D^(alpha-1) in eq. 25", tune=search(0.1, 0.9))
    lam: Real = param(gt=0, lt=1, doc="lambda of [e]^lambda in eq. 25", tune=search(0.2, 0.95))
    xi: Array = array(shape=(12,), ge=0, doc="diagonal of xi (eq. 25)", tune=search(0.1, 10.0, log=True))
    gl_memory: Int = param("steps", ge=1, doc="L of eq. 9, samples of the fractional memory")


class SlidingSettings(ControllerGroup):
    """The reaching law s(k+1) = (I - K) s(k) of DK-FOSMC (eq. 31), shared by Exp-CTFOSMC (eq. 32)."""

    K: Array = array(shape=(12,), ge=0, doc="diagonal of K", tune=search(0.1, 10.0, log=True))


ADAPT = ("none", "rls", "rls_model", "rls_input", "rls_jacobian")


class AdaptSettings(ControllerGroup):
    """Online self-learning in the MPCs (``ffsr.learn.adaptive``, docs/adaptation.md): recursive least squares on
    the lifted model's [A, B] from the measured transitions and on a correction of the DEN's Psi from the measured
    EE motion, with their guards."""

    adapt: Literal[ADAPT] = param(doc="none: the trained models, fixed (the paper); rls: the lifted model's [A B] and "
                                      "the reference layer's Jacobian adapted online; rls_model: [A B] only; "
                                      "rls_input: B only (A kept); rls_jacobian: the Jacobian only")
    adapt_every: Int = param(ge=1, doc="updates between publishing the adapted model to the QP (its maps rebuilt)")
    forgetting: Real = param(gt=0, le=1, doc="RLS forgetting factor lambda")
    covariance_init: Real = param(gt=0, doc="P_0 = this x I: the prior's weight is its inverse")
    outlier_factor: Real = param(gt=1, doc="skip a transition whose error exceeds this x the running RMS")
    spectral_margin: Real = param(ge=0, doc="publish only if rho(A) <= max(rho(A_0), 1) + this")

    @property
    def model(self) -> bool:
        return self.adapt in ("rls", "rls_model", "rls_input")

    @property
    def jacobian(self) -> bool:
        return self.adapt in ("rls", "rls_jacobian")


class ControllerSettings(Settings):
    """Which controllers run, on which learned models, with the hyperparameters they share. The paper's "all
    other hyperparameters remaining identical to those in the proposed method" is kept by sub-groups that several
    constructors share (reference, mpc, fractional, sliding). All keys are flat in ``controller``
    (conf/controller/paper.yaml); ``ffsr.control.registry.ControllerSettings`` adds each controller's own group."""

    KEY: ClassVar[str] = "controller"
    methods: tuple[str, ...] = param(doc="controllers to run: names of ffsr/control/registry.py or of a plug-in")
    model: str = param(doc="the lifted model of the learned-model controllers: dkn_d<d>, linear, or a "
                           "plug-in (ffsr/learn/registry.py)")
    jacobian: str = param(doc="the Jacobian model of the reference layer: den_l<l> (ffsr/learn/registry.py)")
    backend: Literal["numpy", "numba", "auto"] = param(
        doc="the controllers' step: numpy (the reference), numba (compiled, the same torques; ffsr/control/compiled.py), "
            "or auto (numba where it runs here and passes its self-check, else numpy; ffsr/backend.py)")
    gains: Literal["paper", "tuned"] = param(
        doc="paper: the gains of this node (the paper's); tuned: each controller's tuned gains on top "
            "(out_dir/tuning/<controller>/best.yaml, stage tune; docs/tuning.md), its outputs under out_dir/tuned/")
    reference: JointReferenceSettings = param(flat=True)
    mpc: MPCSettings = param(flat=True)
    fractional: FractionalSettings = param(flat=True)
    sliding: SlidingSettings = param(flat=True)
    adaptation: AdaptSettings = param(flat=True)

    def check(self) -> None:
        if not self.methods:
            raise ConfigError(f"{self.key('methods')}: need at least one controller")


class CaseSettings(Settings):
    """A tracking case: a fixed EE target (case 1) or the moving point of eq. 35 (case 2),
    p_ref(t) = target + axis_a cos(omega t) + axis_b sin(omega t) [m], world frame."""

    KEY: ClassVar[str] = "case"
    id: Int = param(ge=1, doc="case number, names out_dir/control/case{id}")
    variant: str = param(doc="a declared variant of the case ('' = the case itself): outputs under "
                             "out_dir/control/case{id}_{variant} (conf/case/case1_paper_scale.yaml)")
    reference: Literal["fixed", "circle"] = param(doc="kind of EE reference")
    target: Array = array("m", shape=(3,), doc="the fixed point, or the centre of the circle")
    axis_a: Array = array("m", shape=(3,), doc="circle: offset multiplying cos(omega t)")
    axis_b: Array = array("m", shape=(3,), doc="circle: offset multiplying sin(omega t)")
    omega: Real = param("rad/s", ge=0, doc="circle: angular rate")
    duration: Real = param("s", gt=0, doc="simulated time")
    theta0: Array = array("rad", shape=(6,), doc="initial joint angles, at rest")


# ----------------------------------------------------------------------------------------------
# the studies (conf/mc, conf/robustness, conf/capture, conf/adaptation): docs/monte_carlo.md, robustness.md
# ----------------------------------------------------------------------------------------------

class MCDrawSettings(Settings):
    """What each episode draws, uniformly, from its own generator [seed, episode]."""

    KEY: ClassVar[str] = "mc.draws"
    mass_spread: Real = param(ge=0, lt=1, doc="each body's mass x U(1 - s, 1 + s), independently")
    inertia_spread: Real = param(ge=0, lt=1, doc="each body's inertia x U(1 - s, 1 + s)")
    disturbance_amplitude: Array = array("N m", shape=(2,), ge=0, doc="range of Delta_m's amplitude")
    disturbance_phase: Array = array("s", shape=(2,), ge=0, doc="range of Delta_m's time shift")
    theta0_spread: Array = array("rad", shape=(6,), ge=0, doc="initial joint angles = sim.theta0 + U(-s, s), per joint")

    def check(self) -> None:
        _check_intervals(self, "disturbance_amplitude", "disturbance_phase")


class TargetSettings(Settings):
    """The EE references: fixed points (like case 1) and eq.-35-like circles (like case 2), placed at target
    configurations drawn in (or around) the data's box of joint angles."""

    KEY: ClassVar[str] = "mc.targets"
    fixed_fraction: Real = param(ge=0, le=1, doc="share of episodes with a fixed point (every 1/f-th, by index)")
    sigma_min: Real = param("m/rad", ge=0, doc="smallest singular value of J_g allowed at a target configuration")
    distance: Array = array("m", shape=(2,), ge=0, doc="range of the reference's start distance from the EE")
    radius: Array = array("m", shape=(2,), gt=0, doc="range of the circles' radius")
    omega: Real = param("rad/s", ge=0, doc="the circles' angular rate (eq. 35: pi / 20)")
    max_tries: Int = param(ge=1, doc="rejection-sampling attempts per target before the stage fails")

    def check(self) -> None:
        _check_intervals(self, "distance", "radius")


class MCTargetSettings(TargetSettings):
    box_fraction: Real = param(gt=0, le=1, doc="target configurations ~ sim.theta0 + U(-f, f) sim.excitation.theta_range")


class ScaleSettings(Settings):
    """The reconstruction of the paper's case scale (ffsr/scale.py, docs/control.md)."""

    KEY: ClassVar[str] = "scale"
    cases: ints(1) = param(doc="the cases reconstructed (1: Table 5, 2: Table 6)")
    controller: str = param(doc="the controller whose error curve the rule assumes (the paper's proposed method)")
    grid: tuple[Real, ...] = param(doc="the starts s >= 1 tried along the ray, ascending (1 = the case itself)")
    max_duration: Real = param("s", gt=0, doc="how long each start runs")
    iterations: Int = param(ge=0, doc="bisection steps inside the bracket")
    tolerance: Real = param("m", gt=0, doc="the success tolerance of a run's outcome (a usable start stays on the target)")

    def check(self) -> None:
        g = list(self.grid)
        if len(g) < 2 or g != sorted(g) or g[0] < 1:
            raise ConfigError(f"{self.key('grid')}: at least two starts s >= 1, ascending; got {g}")
        if not set(self.cases) <= {1, 2}:
            raise ConfigError(f"{self.key('cases')}: the paper's cases are 1 (Table 5) and 2 (Table 6); got "
                              f"{list(self.cases)}")


class ReadingSettings(Settings):
    """Other fair readings of what the paper leaves open (docs/control.md, docs/learning.md): every closed-loop
    stage that honours them runs each controller again under each, and the tables stage tests every paper claim
    under every one (ffsr/report/readings.py)."""

    KEY: ClassVar[str] = "readings"
    models: tuple[str, ...] = param(doc="lifted models that read the paper's DKN otherwise: every controller that uses a "
                                        "model runs on each (variant <controller>@<model>)")
    gains: tuple[str, ...] = param(doc="other readings of a controller's gains on controller.model, each "
                                       "'<controller>:<key>=<value>' (variant <controller>[<key>=<value>])")

    def check(self) -> None:
        for i, r in enumerate(self.gains):
            reading_change(r, self.key(f"gains[{i}]"))


class MCAblationSettings(Settings):
    """Closed-loop model ablation: controllers run with other lifted models on the first ``episodes`` draws."""

    KEY: ClassVar[str] = "mc.ablation"
    episodes: Int = param(ge=0, doc="episodes 0 .. n-1 also run the ablation variants (0 = none)")
    controllers: tuple[str, ...] = param(doc="controllers that run every ablation model (variant <controller>@<model>)")
    models: tuple[str, ...] = param(doc="lifted models (ffsr/learn/registry.py): dkn_d<d>, linear, or a plug-in")
    readings: tuple[str, ...] = param(doc="other readings of a controller's gains on controller.model, each "
                                          "'<controller>:<key>=<value>' (variant <controller>[<key>=<value>])")

    def check(self) -> None:
        for i, r in enumerate(self.readings):
            reading_change(r, self.key(f"readings[{i}]"))


def reading_change(reading: str, key: str) -> tuple[str, str, Any]:
    """(controller, key, value) of a reading '<controller>:<key>=<value>' (the value parsed as YAML); a ConfigError
    naming ``key`` for another shape."""
    import yaml

    head, _, value = reading.partition("=")
    method, _, name = head.partition(":")
    if not (method and name and value):
        raise ConfigError(f"{key}: a reading is '<controller>:<key>=<value>', e.g. dk_fosmc:dk_form=discrete; "
                          f"got {reading!r}")
    return method, name, yaml.safe_load(value)


class StudyRunSettings(Settings):
    """How a study's units are run: none of these keys changes a number (they are left out of the store's key)."""

    batch: Int = param(ge=1, doc="units whose plants step in lockstep as one batch; 1 = each alone (the same rows)")
    workers: Int = param(ge=0, doc="processes of this run; 0 = one per core for shard=-1, one for a single shard")
    shard: Int = param(ge=-1, doc="run only the units u with u % num_shards == shard; -1 = all, then merge")
    num_shards: Int = param(ge=1, doc="shards the units are dealt into")
    confidence: Real = param(gt=0, lt=1, doc="level of every interval")
    bootstrap_resamples: Int = param(ge=100, doc="resamples of each bootstrap interval")

    def check(self) -> None:
        _check_shard(self, self.path)


class MCSettings(StudyRunSettings):
    KEY: ClassVar[str] = "mc"
    episodes: Int = param(ge=1, doc="episodes; every controller of controller.methods runs each (paired design)")
    duration: Real = param("s", gt=0, doc="simulated time per episode")
    success_tolerance: Real = param("m", gt=0, doc="success: mean EE error over the last window below")
    success_window: Real = param("s", gt=0, doc="the final window of success and final_error")
    record: Bool = param(doc="rerun recordings of the reference controller's best, median and worst episode "
                             "(by RMSE), and of every controller on the median one")
    reference: str = param(doc="the controller every other variant is paired against (the summary's paired tests)")
    diagnose: Int = param(ge=0, doc="bad episodes (outcome lost, saturated, far or faulted) rerun with their "
                                    "diagnostics per main controller, with its worst (bad_episodes.csv); 0 = none")
    draws: MCDrawSettings = param()
    targets: MCTargetSettings = param()
    ablation: MCAblationSettings = param()

    def check(self) -> None:
        super().check()
        if self.ablation.episodes > self.episodes:
            raise ConfigError(f"{self.key('ablation.episodes')}: must lie in [0, {self.episodes}] "
                              f"(mc.episodes), got {self.ablation.episodes}")
        _check_window(self, "mc")


DISTANCES = ("inside", "edge", "beyond")
MAP_AXES = ("spread", "heavier", "disturbance", "distance")
Distance = Literal[DISTANCES]


class TuneSettings(Settings):
    """The tuning stage (stage tune, docs/tuning.md): a seeded Optuna study over one controller's declared gains, each
    trial the mean cost over the same tuning draws (the Monte Carlo's distributions, a stream of their own)."""

    KEY: ClassVar[str] = "tune"
    trials: Int = param(ge=1, doc="the budget: trials per controller, the paper's gains the first (finished and failed "
                                  "ones count)")
    draws: Int = param(ge=1, doc="tuning draws per trial (plant, disturbance, start, reference; fixed points and "
                                 "circles as mc.targets.fixed_fraction)")
    sampler: Literal["tpe", "random"] = param(doc="Optuna's sampler: tpe (tree-structured Parzen estimator) or random")
    sampler_seed: Int = param(ge=0, doc="the sampler's seed (each trial's sampler seeded by it and the trial's number)")
    startup_trials: Int = param(ge=0, doc="TPE's random trials before it models the objective (the paper's counts)")
    workers: Int = param(ge=1, doc="processes running trials on one storage; 1 = one after another, the same study on "
                                   "every run")
    storage: str = param(doc="'' = Optuna's journal file under out_dir/.cache/tuning/ (copied to the outputs); or an "
                             "RDB URL shared by many workers (postgresql://..., sqlite:///...)")
    ranges: dict[str, tuple[float, float]] = param(doc="gain name -> [low, high] in place of its declared search range "
                                                       "(an array gain's: of its scale factor)")


class MapCellSettings(Settings):
    """One point of the map: per-body uncertainty, a systematically heavier plant, the disturbance, the targets."""

    KEY: ClassVar[str] = "robustness.nominal"
    spread: Real = param(ge=0, lt=1, doc="each body's mass and inertia x U(1 - s, 1 + s)")
    heavier: Real = param(gt=0, doc="every body's mass and inertia x this, on top")
    disturbance: Real = param(ge=0, doc="Delta_m's amplitude in units of robustness.disturbance_amplitude")
    distance: Distance = param(doc="where the target configurations lie against the data's box")


class MapAxesSettings(Settings):
    """The values of each axis; a one-axis sweep varies one of them with the others at robustness.nominal."""

    KEY: ClassVar[str] = "robustness.axes"
    spread: Array = array(ge=0, lt=1, doc="per-body uncertainty half-widths")
    heavier: Array = array(gt=0, doc="heavier-plant factors")
    disturbance: Array = array(ge=0, doc="disturbance amplitudes, in units of robustness.disturbance_amplitude")
    distance: tuple[Distance, ...] = param(doc="target placements (robustness.bands)")

    def check(self) -> None:
        for name in MAP_AXES:
            values = list(np.asarray(getattr(self, name)).tolist())
            if len(values) == 0:
                raise ConfigError(f"{self.key(name)}: need at least one value (an empty axis has no cell)")
            if len(set(values)) != len(values):
                raise ConfigError(f"{self.key(name)}: values repeat, got {values}")


class MapBandSettings(Settings):
    """Target configurations by their largest joint offset from sim.theta0, in units of the data's half-range
    sim.excitation.theta_range: [low, high] per placement."""

    KEY: ClassVar[str] = "robustness.bands"
    inside: Array = array(shape=(2,), ge=0, doc="inside the data's box (0 = uniform in the box of the high end)")
    edge: Array = array(shape=(2,), ge=0, doc="at the data's edge")
    beyond: Array = array(shape=(2,), ge=0, doc="beyond it")

    def check(self) -> None:
        _check_intervals(self, *DISTANCES)


class HeatmapSettings(Settings):
    """The success heat map over two axes of the robustness map."""

    KEY: ClassVar[str] = "robustness.heatmap"
    axes: tuple[Literal[MAP_AXES], ...] = param(doc="the two axes of the success heat map")
    episodes: Int = param(ge=0, doc="episodes per heat-map cell (0 = no heat map)")

    def check(self) -> None:
        if len(self.axes) != 2 or self.axes[0] == self.axes[1]:
            raise ConfigError(f"{self.key('axes')}: need two different axes of {', '.join(MAP_AXES)}, "
                              f"got {list(self.axes)}")


class RobustnessSettings(StudyRunSettings):
    KEY: ClassVar[str] = "robustness"
    episodes: Int = param(ge=1, doc="episodes per cell of the one-axis sweeps; every controller runs each")
    duration: Real = param("s", gt=0, doc="simulated time per episode")
    disturbance_amplitude: Real = param("N m", ge=0, doc="Delta_m's amplitude at disturbance = 1 (the paper's)")
    disturbance_phase: Array = array("s", shape=(2,), ge=0, doc="range of Delta_m's time shift")
    theta0_spread: Array = array("rad", shape=(6,), ge=0, doc="start = sim.theta0 + U(-s, s), per joint")
    success_tolerance: Real = param("m", gt=0, doc="success: mean EE error over the last window below")
    success_window: Real = param("s", gt=0, doc="the final window of success and final_error")
    success_level: Real = param(ge=0, le=1, doc="the success rate a controller 'holds' at (the report's sentences)")
    psi_every: Int = param(ge=1, doc="the DEN's Psi against the plant's J_g every this many steps")
    nominal: MapCellSettings = param()
    axes: MapAxesSettings = param()
    bands: MapBandSettings = param()
    heatmap: HeatmapSettings = param()
    targets: TargetSettings = param()

    def check(self) -> None:
        super().check()
        _check_window(self, "robustness")
        if self.heatmap.episodes > self.episodes:
            raise ConfigError(f"{self.key('heatmap.episodes')}: must lie in [0, {self.episodes}] "
                              f"(robustness.episodes), got {self.heatmap.episodes}")
        _check_intervals(self, "disturbance_phase")


class CaptureSettings(StudyRunSettings):
    """The satellite-capture scenario: the EE grasps a payload at rest (a solid sphere) at ``time``, then holds
    the grasp point; the controllers keep their nominal model."""

    KEY: ClassVar[str] = "capture"
    time: Real = param("s", gt=0, doc="when the EE grasps the payload")
    duration: Real = param("s", gt=0, doc="simulated time per episode")
    masses: Array = array("kg", gt=0, doc="payload masses, one run of every controller each")
    radius: Real = param("m", gt=0, doc="the payload sphere's radius (its inertia 2/5 m r^2)")
    kind: Literal["fixed", "circle"] = param(doc="the approach: a fixed point or a circle (moving at the grasp)")
    episodes: Int = param(ge=1, doc="episodes (Monte Carlo draws of plant, start and path) per mass")
    recovery_band: Real = param("m", gt=0, doc="recovered: the error stays below this after the grasp")
    record_episode: Int = param(ge=-1, doc="the episode recorded for every controller and mass (-1 = none)")

    def check(self) -> None:
        super().check()
        if self.time >= self.duration:
            raise ConfigError(f"{self.key('time')}: must lie in (0, {self.duration:g}) [s] (capture.duration: the "
                              f"grasp must happen inside the episode), got {self.time:g}")
        if len(self.masses) == 0:
            raise ConfigError(f"{self.key('masses')}: need at least one payload mass")
        if self.record_episode >= self.episodes:
            raise ConfigError(f"{self.key('record_episode')}: must lie in [-1, {self.episodes - 1}] "
                              f"(capture.episodes), got {self.record_episode}")


class AdaptationStudySettings(StudyRunSettings):
    """What online self-learning buys (stage adaptation, docs/adaptation.md): each controller of ``methods``
    fixed (controller.adapt=none) and adaptive (``adaptive``) on the same draws: the capture scenario at every
    mass of capture.masses, and map cells around robustness.nominal (heavier plants, a wider spread, the nominal
    plant itself)."""

    KEY: ClassVar[str] = "adaptation"
    methods: tuple[str, ...] = param(doc="the controllers compared fixed against adaptive")
    adaptive: Literal[ADAPT[1:]] = param(doc="the adaptive arm's controller.adapt")
    capture_episodes: Int = param(ge=0, doc="capture episodes per payload mass (the capture stage's first draws)")
    map_episodes: Int = param(ge=0, doc="episodes per map cell (the robustness stage's first draws of the cell)")
    heavier: Array = array(gt=0, doc="map cells: robustness.nominal made this much heavier")
    spread: Array = array(ge=0, lt=1, doc="map cells: robustness.nominal with this spread")
    nominal_plant: Bool = param(doc="also the nominal plant itself (spread 0, heavier 1)")
    speedup_target: Real = param(gt=0, lt=1, doc="the recovery speed-up the report tests for (1 - adaptive / fixed)")
    nominal_tolerance: Real = param(gt=0, doc="adaptive RMSE within this of the fixed on the nominal plant")
    record_episode: Int = param(ge=-1, doc="the capture episode recorded at the largest mass, both arms (-1 = none)")

    def check(self) -> None:
        super().check()
        if not self.methods:
            raise ConfigError(f"{self.key('methods')}: need at least one controller")
        if not self.capture_episodes and not self.map_episodes:
            raise ConfigError(f"{self.key('capture_episodes')}: no episodes at all (capture_episodes and "
                              "map_episodes are both 0)")
        if self.record_episode >= self.capture_episodes:
            raise ConfigError(f"{self.key('record_episode')}: must lie in [-1, {self.capture_episodes - 1}] "
                              f"(adaptation.capture_episodes), got {self.record_episode}")


class ModelSwapSettings(Settings):
    """Which network carries a training run's closed-loop result (stage model_swap, docs/seeds.md): the Monte Carlo
    draws with the DEN of one training seed and the lifted model of another, every ordered pair of ``seeds``."""

    KEY: ClassVar[str] = "model_swap"
    seeds: ints(0) = param(doc="the training seeds crossed; [] = 0 and every seed of train.seeds")
    episodes: Int = param(ge=1, doc="the Monte Carlo draws 0 .. episodes - 1 each pairing runs")
    psi_every: Int = param(ge=1, doc="control steps between two checks of the DEN's Jacobian along a run")

    def check(self) -> None:
        if len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"{self.key('seeds')}: a seed repeated in {list(self.seeds)}")
