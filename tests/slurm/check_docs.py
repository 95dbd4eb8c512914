#!/usr/bin/env python3
"""Checks that the scripts and manifests shown in docs/scaling.md are the files themselves.

A code block in the page that copies a file is preceded by a line `<!-- file: PATH -->`, PATH
relative to docs/. The check fails when such a block differs from its file, when a marker has no
code block after it or names a file that does not exist, and when a file in docs/slurm/ or
docs/kubernetes/ is not shown. `--fix` rewrites the blocks from the files instead.

Usage: check_docs.py [--fix]   (run from anywhere; it finds the repository from its own path)
"""

import difflib
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"
PAGE = DOCS / "scaling.md"
SHOWN_DIRS = ["slurm", "kubernetes"]
MARKER = re.compile(r"^<!-- file: (\S+) -->$")
FENCE = re.compile(r"^```")


def main() -> int:
    fix = sys.argv[1:] == ["--fix"]
    if sys.argv[1:] and not fix:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    lines = PAGE.read_text().split("\n")
    out: list[str] = []
    errors: list[str] = []
    shown: set[str] = set()
    i = 0
    while i < len(lines):
        line = lines[i]
        out.append(line)
        i += 1
        m = MARKER.match(line)
        if not m:
            continue
        name = m.group(1)
        shown.add(name)
        where = f"{PAGE.relative_to(REPO)}:{i}"
        if i >= len(lines) or not FENCE.match(lines[i]):
            errors.append(f"{where}: the marker for {name} is not followed by a code block")
            continue
        out.append(lines[i])
        i += 1
        start = i
        while i < len(lines) and lines[i] != "```":
            i += 1
        if i >= len(lines):
            errors.append(f"{where}: the code block for {name} is not closed")
            break
        block = "\n".join(lines[start:i]) + "\n"
        path = DOCS / name
        if not path.is_file():
            errors.append(f"{where}: {name} does not exist (looked for {path})")
            out.extend(lines[start:i])
            continue
        text = path.read_text()
        if fix:
            out.extend(text.rstrip("\n").split("\n"))
        else:
            out.extend(lines[start:i])
            if block != text:
                diff = difflib.unified_diff(
                    text.splitlines(), block.splitlines(), f"docs/{name}", where, lineterm=""
                )
                errors.append(f"{where}: the copy of docs/{name} differs from the file:\n"
                              + "\n".join(diff))
    for d in SHOWN_DIRS:
        for path in sorted((DOCS / d).glob("*")):
            name = path.relative_to(DOCS).as_posix()
            if path.is_file() and name not in shown:
                errors.append(f"{PAGE.relative_to(REPO)}: docs/{name} is not shown "
                              f"(no <!-- file: {name} --> block)")
    if fix:
        PAGE.write_text("\n".join(out))
        print(f"rewrote the file blocks of {PAGE.relative_to(REPO)}")
    for e in errors:
        print(f"error: {e}", file=sys.stderr)
    if errors:
        return 1
    print(f"docs: {len(shown)} file(s) shown in {PAGE.relative_to(REPO)} match their files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
