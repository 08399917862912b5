"""What the generators of tools/ share: write a generated file, or with ``--check`` say whether it is current."""
from __future__ import annotations

import sys
from pathlib import Path


def write_or_check(path: Path, text: str, command: str) -> int:
    """Rewrite ``path`` with ``text``; with ``--check`` on the command line, exit status 1 if it differs."""
    if "--check" in sys.argv:
        if not path.is_file() or path.read_text() != text:
            print(f"{path} is not current: run {command}", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    print(f"wrote {path}")
    return 0
