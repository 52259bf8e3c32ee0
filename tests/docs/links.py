#!/usr/bin/env python3
"""ctest driver (label docs): every relative link and image of the repository's Markdown files
points at a file that exists. Usage: links.py REPOSITORY_ROOT; exit 1 with one line per broken
link (file:line: target)."""
import pathlib
import re
import subprocess
import sys

root = pathlib.Path(sys.argv[1]).resolve()
tracked = subprocess.run(["git", "-C", str(root), "ls-files", "*.md"], capture_output=True,
                         text=True, check=True).stdout.split()
link = re.compile(r"\]\(([^)\s]+)\)")
broken = []
for name in tracked:
    path = root / name
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        for target in link.findall(line):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue  # a URL or an anchor in the same page
            if not (path.parent / target.split("#")[0]).exists():
                broken.append(f"{name}:{number}: {target}")
print("\n".join(broken) if broken else f"{len(tracked)} Markdown files, every relative link resolves")
sys.exit(1 if broken else 0)
