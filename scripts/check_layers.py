#!/usr/bin/env python3
"""The layering rules of electrodem's code (ARCHITECTURE.md, "Layers"), checked on every
#include "electrodem/..." of src/, include/, apps/ and python/.

Layers, lowest first; a file may include its own layer and the layers below it, except where
a rule below says otherwise:

  core      include/electrodem/core
  laws      include/electrodem/force/models (each law's own header: pure functions of core)
  state     particles and species
  geometry  pair geometry, walls, shapes, the periodic box
  packing   random sequential addition
  neighbor  interaction lists: never the laws (they take a NearFieldRange, not a law)
  force     the force field, the contact kernel, the contact history, the choice of laws
  system    the System (particles, force field, lists, history, time)
  integrate the integrators: they advance a System and know nothing of runs
  sim       runs, snapshots, analysis and measurements
  parallel  MPI domain decomposition: partition, migration, halos, reproducible reductions,
            a System spread over ranks
  io        scenario files and output files
  render    pictures: core, state, geometry and render, and of io only io/files.hpp
  driver    the run driver (a scenario into its output folder)
  apps, python  the front ends (anything below)

The build runs this check before compiling the core, so a forbidden include fails the build
with the file, the line and the rule. Usage: check_layers.py [REPOSITORY_ROOT]; exit 1 with one
line per offending include, 0 when every include keeps the rules.
"""
import pathlib
import re
import sys

ORDER = ["core", "laws", "state", "geometry", "packing", "neighbor", "force", "system",
         "integrate", "sim", "parallel", "io", "render", "driver", "apps", "python"]
RANK = {name: k for k, name in enumerate(ORDER)}

# Exceptions to "own layer and below".
FORBIDDEN = {("neighbor", "laws"): "the interaction lists never reach the laws"}
RENDER_MAY = {"core", "state", "geometry", "render"}
RENDER_IO_HEADERS = {"electrodem/io/files.hpp"}

INCLUDE = re.compile(r'^\s*#\s*include\s+"(electrodem/[^"]+)"')


def layer_of_header(header):
    """The layer of an include path electrodem/<folder>/..."""
    parts = header.split("/")
    if len(parts) < 3:
        return None
    if parts[1] == "force" and parts[2] == "models":
        return "laws"
    return parts[1] if parts[1] in RANK else None


def layer_of_file(rel):
    parts = rel.parts
    if parts[0] in ("apps", "python"):
        return parts[0]
    if parts[0] == "include" and len(parts) >= 4 and parts[1] == "electrodem":
        return layer_of_header("/".join(parts[1:]))
    if parts[0] == "src" and len(parts) >= 3:
        return layer_of_header("electrodem/" + "/".join(parts[1:]))
    return None


def check(root):
    problems = []
    files = []
    for top in ("src", "include", "apps", "python"):
        base = root / top
        if base.is_dir():
            files += [p for p in base.rglob("*") if p.suffix in (".cpp", ".hpp", ".h")]
    for path in sorted(files):
        rel = path.relative_to(root)
        mine = layer_of_file(rel)
        if mine is None:
            problems.append(f"{rel}: not in any layer (a folder this check does not know: add "
                            f"it to scripts/check_layers.py and ARCHITECTURE.md)")
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            header = m.group(1)
            theirs = layer_of_header(header)
            if theirs is None:
                problems.append(f"{rel}:{n}: includes {header}, which is in no layer")
                continue
            why = None
            if (mine, theirs) in FORBIDDEN:
                why = FORBIDDEN[(mine, theirs)]
            elif mine == "render":
                if theirs not in RENDER_MAY and header not in RENDER_IO_HEADERS:
                    why = ("render reads state and writes files: core, state, geometry and, of "
                           "io, io/files.hpp only")
            elif RANK[theirs] > RANK[mine]:
                why = f"layer {mine} may not reach the higher layer {theirs}"
            if why:
                problems.append(f"{rel}:{n}: #include \"{header}\": {why}")
    return problems


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else
                        pathlib.Path(__file__).resolve().parents[1]).resolve()
    problems = check(root)
    for p in problems:
        print(f"layering: {p}", file=sys.stderr)
    if problems:
        print(f"layering: {len(problems)} include(s) break the rules of ARCHITECTURE.md "
              f"(scripts/check_layers.py)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
