"""Write the code and config dependencies of every stage of dvc.yaml from what the stage really uses: its module's
import closure inside ffsr/ and pipelines/ (``ffsr.provenance``, which a study's store key uses too) and the conf/
files its primary config composes. A folder stands for its files where the stage uses every one of them (so a new
controller module under ffsr/control/ needs no edit here); data dependencies (${out_dir}/..., docs/*.csv) are kept.

    python tools/dvc_deps.py            # rewrite the deps of dvc.yaml
    python tools/dvc_deps.py --check    # exit 1 if dvc.yaml is not current (tests/test_dvc.py runs this check)
"""
from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ffsr import provenance  # noqa: E402
from tools.generated import write_or_check  # noqa: E402

DVC = ROOT / "dvc.yaml"
OUT = "${out_dir}"
FOLDERS = ("ffsr/control", "ffsr/report", "ffsr/study", "ffsr/studies", "ffsr/learn", "ffsr/bench")


def config_name(module_path: Path) -> str:
    """The primary config of a stage module: ``main = entry(run, "<name>")`` (``pipelines._app.entry``)."""
    for node in ast.walk(ast.parse(module_path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "entry":
            return node.args[1].value
    raise AssertionError(f"{module_path}: no main = entry(run, <config name>)")


def composed_files(name: str, choices: dict[str, str]) -> set[Path]:
    """conf/<name>.yaml and every group file its defaults list pulls in (hydra's own groups excluded); a plain
    entry inside a group file names a file of the same group."""
    path = ROOT / "conf" / f"{name}.yaml"
    files = {path}
    group_dir = name.rsplit("/", 1)[0] + "/" if "/" in name else ""
    for entry in yaml.safe_load(path.read_text()).get("defaults", []):
        if isinstance(entry, str):
            if entry != "_self_":
                files |= composed_files(group_dir + entry, choices)
            continue
        (group, option), = entry.items()
        if group.startswith("override ") or group.startswith("hydra/"):
            continue
        group = group.split("@")[0]
        option = choices.get(group, option)
        files |= composed_files(f"{group}/{option}", choices) if (ROOT / "conf" / group / f"{option}.yaml").is_file() \
            else set()
    return files


def stage_files(cmd: str) -> set[str]:
    """Every code and config file (relative to the checkout) the command of a stage uses."""
    module = cmd.split("-m ")[1].split()[0]
    path = provenance.module_file(module)
    choices = dict(m.groups() for m in re.finditer(r"(?:^|\s)([a-z_]+)=([a-z0-9_]+)(?=\s|$)", cmd)
                   if (ROOT / "conf" / m.group(1)).is_dir())
    files = provenance.import_closure([path], ("ffsr", "pipelines")) | composed_files(config_name(path), choices)
    return {str(f.relative_to(ROOT)) for f in files}


def _folder_files(folder: str) -> set[str]:
    return {str(p.relative_to(ROOT)) for p in (ROOT / folder).glob("*.py")
            if p.name != "__init__.py" or provenance._has_code(p)}


def deps(cmd: str) -> list[str]:
    """The stage's code and config deps, a folder of FOLDERS in place of its files where the stage uses them all."""
    files = stage_files(cmd)
    for folder in FOLDERS:
        inside = _folder_files(folder)
        if inside and inside <= files:
            files = (files - inside) | {folder}
    return sorted(files, key=lambda f: (not f.startswith("pipelines/"), not f.startswith("ffsr/"), f))


def is_data(dep: str) -> bool:
    return dep.startswith(OUT) or (dep.startswith("docs/") and not dep.endswith(".py"))


def rewrite(text: str) -> str:
    """dvc.yaml with every stage's non-data deps replaced by :func:`deps` (comments and the rest kept)."""
    stages = yaml.safe_load(text)["stages"]
    lines, out, i, stage = text.splitlines(), [], 0, None
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^  ([a-z_0-9]+):\s*$", line)
        if m:
            stage = m.group(1)
        out.append(line)
        if stage and re.match(r"^    deps:\s*$", line):
            i += 1
            kept = []
            while i < len(lines) and re.match(r"^      - ", lines[i]):
                dep = lines[i].split("- ", 1)[1].strip()
                if is_data(dep):
                    kept.append(dep)
                i += 1
            out += [f"      - {d}" for d in deps(stages[stage]["cmd"]) + kept]
            continue
        i += 1
    return "\n".join(out) + "\n"


def main() -> int:
    return write_or_check(DVC, rewrite(DVC.read_text()), "python tools/dvc_deps.py")


if __name__ == "__main__":
    sys.exit(main())
