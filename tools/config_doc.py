"""Write docs/config.md: every settings key, its type, allowed range, unit, default and meaning, generated from the
schema (ffsr/config.py, the controllers' own groups, ffsr/schema.py) and the defaults conf/ composes.

    python tools/config_doc.py            # rewrite docs/config.md
    python tools/config_doc.py --check    # exit 1 if it is not current (tests/test_config.py runs this check)
"""
from __future__ import annotations

import json
import sys
import typing
from functools import cache
from pathlib import Path
from typing import Literal

from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ffsr import config, schema  # noqa: E402
from tools.generated import write_or_check  # noqa: E402

DOC = ROOT / "docs" / "config.md"
PREFERRED = {"mc": "monte_carlo", "controller": "control_case1", "case": "control_case1", "robot": "simulate",
             "sim": "simulate", "record": "simulate"}


def groups() -> list[type]:
    """Every top-level settings group the stages load: a class of ffsr.config, a controller's or a model's own
    module, found after importing every stage (the most derived class where several share a key)."""
    import importlib
    import pkgutil

    import pipelines
    for m in pkgutil.iter_modules(pipelines.__path__):
        importlib.import_module(f"pipelines.{m.name}")
    seen, todo = [], list(config.Settings.__subclasses__())
    while todo:
        cls = todo.pop(0)
        todo += cls.__subclasses__()
        seen.append(cls)
    top = [c for c in seen if ("." not in c.KEY and c.KEY) or (c.KEY == "" and c.SHARES_NODE)]
    top = [c for c in top if not issubclass(c, config.ControllerGroup) and c.__module__.startswith(("ffsr", "pipelines"))]
    return [c for c in top if not any(o is not c and issubclass(o, c) and o.KEY == c.KEY for o in top)]


@cache
def composed(stage: str):
    """A stage's composed defaults, composed once per stage (Hydra's compose is most of this tool's time)."""
    from tests.stage_utils import compose_config

    return compose_config(stage)


def stage_of(cls) -> str:
    """The stage whose composed defaults the reference shows: the one named after the group, else the first that
    composes it."""
    names = sorted(p.stem for p in (ROOT / "conf").glob("*.yaml") if p.stem != "stage")
    key = cls.KEY or next(iter(cls.model_fields))   # a group at the root: its first key
    for name in [PREFERRED.get(cls.KEY, ""), cls.KEY, f"train_{cls.KEY}", *names]:
        if name in names and OmegaConf.select(composed(name), key) is not None:
            return name
    raise AssertionError(f"no stage composes {cls.KEY}")


def type_text(ann, extra: dict) -> str:
    origin, args = typing.get_origin(ann), typing.get_args(ann)
    if origin is typing.Annotated:
        return type_text(args[0], extra)
    if origin is Literal:
        return " \\| ".join(map(str, args))
    if origin is tuple:
        return f"list of {type_text(args[0], {})}"
    if origin is dict:
        return f"map {type_text(args[0], {})} -> {type_text(args[1], {})}"
    if ann is typing.Any:
        return "any"
    name = getattr(ann, "__name__", str(ann))
    if name == "ndarray":
        shape = extra.get("shape")
        return f"floats {tuple(shape)}" if shape else "floats"
    return {"StrictBool": "bool"}.get(name, name)


def range_text(info, ann) -> str:
    extra = info.json_schema_extra or {}
    bounds = extra.get("bounds")
    if bounds is None:
        bounds, _ = schema._meta(info, typing.get_args(ann)[0] if typing.get_origin(ann) is tuple else None)
    return schema.allowed_range(bounds) if bounds else ""


def fmt(value) -> str:
    value = OmegaConf.to_container(value) if OmegaConf.is_config(value) else value
    text = json.dumps(value) if isinstance(value, (list, dict)) else repr(value)
    return f"`{text[:70] + ' ...' if len(text) > 70 else text}`"


def cell(text: str) -> str:
    return text.replace("|", "\\|")


def rows(cls, node, path: str):
    for name, info in cls.model_fields.items():
        sub = schema.sub_model(cls, name)
        flat = name in schema.flat_fields(cls)
        if sub is not None:
            yield from rows(sub, node if flat else node.get(name), path if flat else schema.join(path, name))
            continue
        extra = info.json_schema_extra or {}
        unit = extra.get("unit", "-")
        default = node.get(name) if node is not None else None
        search = extra.get("search")
        tuned = (f"; tuned over {'its scale' if 'bounds' in extra else 'values'} in [{search['low']:g}, "
                 f"{search['high']:g}]{', log-uniform' if search['log'] else ''} (docs/tuning.md)") if search else ""
        yield (schema.join(path, name), type_text(info.annotation, extra), range_text(info, info.annotation),
               "" if unit == "-" else unit, fmt(default), (info.description or "") + tuned)


def document() -> str:
    out = ["# Settings reference", "",
           "Generated by `python tools/config_doc.py` from the schema (`ffsr/config.py`, each controller's own group "
           "in its module, `ffsr/schema.py`) and the defaults `conf/` composes; `tests/test_config.py` keeps it "
           "current. Every key is checked when a stage starts: a bad value ends in one line `error: <key>: ... "
           "(allowed range)` and exit status 2. Defaults live only in `conf/`; the default shown is the one the "
           "named stage composes (another stage may override it, e.g. `sim.substeps` in the studies).", ""]
    for cls in sorted(groups(), key=lambda c: (c.KEY, c.__name__)):
        stage = stage_of(cls)
        cfg = composed(stage)
        node = OmegaConf.select(cfg, cls.KEY) if cls.KEY else cfg
        title = cls.KEY or "(root)"
        doc = " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split())
        out += [f"## `{title}` ({cls.__name__}, defaults of `{stage}`)", "", doc, "",
                "| key | type | allowed | unit | default | meaning |", "|---|---|---|---|---|---|"]
        out += [f"| `{k}` | {t} | {r} | {u} | {d} | {cell(m)} |" for k, t, r, u, d, m in rows(cls, node, cls.KEY)]
        out.append("")
    return "\n".join(out)


def main() -> int:
    return write_or_check(DOC, document(), "python tools/config_doc.py")


if __name__ == "__main__":
    sys.exit(main())
