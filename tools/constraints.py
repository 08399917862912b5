"""Print constraints.txt: the exact installed version of every package that ``ffsr[dev]`` pulls in
(its requirement closure in this environment, torch without its local build label).

    python tools/constraints.py > constraints.txt
"""
from __future__ import annotations

import importlib.metadata as md

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

HEADER = """\
# Exact versions of every package ffsr[dev] installs, from a working install (Python 3.11, x86_64, CPU torch),
# so that a rerun next year resolves what produced the committed dvc.lock. Used by .ci/run and the README:
#   pip install torch==2.13.0 && pip install -c constraints.txt -e ".[dev]"
# pyproject.toml keeps the loose ranges for installing ffsr as a library. Regenerate after an upgrade with
#   python tools/constraints.py > constraints.txt"""


def closure(name: str, extras: tuple[str, ...] = (), seen: dict | None = None) -> dict:
    seen = {} if seen is None else seen
    try:
        dist = md.distribution(name)
    except md.PackageNotFoundError:
        return seen
    seen.setdefault(canonicalize_name(name), dist)
    for raw in dist.requires or []:
        req = Requirement(raw)
        wanted = req.marker is None or any(req.marker.evaluate({"extra": e}) for e in ("", *extras))
        if wanted and (canonicalize_name(req.name) not in seen or req.extras):
            closure(req.name, tuple(req.extras), seen)
    return seen


def main() -> None:
    dists = closure("ffsr", ("dev",))
    print(HEADER)
    for key, dist in sorted(dists.items()):
        if key != "ffsr":
            version = dist.version.split("+")[0] if key == "torch" else dist.version
            print(f"{dist.metadata['Name']}=={version}")


if __name__ == "__main__":
    main()
