#!/usr/bin/env bash
# ctest driver (label cli): walls.vtp, the walls for ParaView (docs/running.md). The patterned
# substrate has a plane, a box and an STL mesh: one square, six faces and one triangle per
# facet, each polygon's `wall` its [[walls]] index; the square lies in its plane and reaches
# past every particle; the box's faces have its corners; the mesh's points are the STL's
# vertices. A run of a scenario without walls writes none.
# Usage: walls.sh ELECTRODEM SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
py=/usr/bin/python3
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }
"$bin" run "$scenarios/patterned_substrate.toml" --out "$out/ps" -q --set scenario.duration=0.01 \
  >/dev/null || fail "patterned_substrate: exit $?"
"$py" - "$out/ps" "$scenarios/patterned_substrate_ridge.stl" "$scenarios/patterned_substrate.toml" <<'PY' || fail "walls.vtp of the patterned substrate"
import sys, tomllib, xml.etree.ElementTree as ET
folder, stl, scenario = sys.argv[1:4]
root = ET.parse(folder + "/walls.vtp").getroot()
piece = root.find("PolyData/Piece")
arrays = {a.get("Name"): a.text.split() for a in piece.iter("DataArray")}
pts = [float(v) for v in piece.find("Points/DataArray").text.split()]
pts = [tuple(pts[k:k + 3]) for k in range(0, len(pts), 3)]
conn = [int(v) for v in arrays["connectivity"]]
offs = [int(v) for v in arrays["offsets"]]
wall = [int(v) for v in arrays["wall"]]
polys = [conn[(offs[k - 1] if k else 0):offs[k]] for k in range(len(offs))]
facets = [l.split()[1:] for l in open(stl) if l.strip().startswith("vertex")]
assert int(piece.get("NumberOfPolys")) == len(polys) == len(wall), piece.attrib
assert wall == [0] + [1] * 6 + [2] * (len(facets) // 3), wall
walls = tomllib.load(open(scenario, "rb"))["walls"]
# The plane's square: four points on the plane, around every particle of the first frame.
p0, n = walls[0].get("point", [-2.0, 0.0, 0.0]), walls[0].get("normal", [1.0, 0.0, 0.0])
sq = [pts[k] for k in polys[0]]
assert len(sq) == 4
for q in sq:
    assert abs(sum((q[d] - p0[d]) * n[d] for d in range(3))) < 1e-12, (q, p0, n)
# The box: every face's points are corners of [lo, hi].
lo, hi = walls[1]["lo"], walls[1]["hi"]
for poly in polys[1:7]:
    assert len(poly) == 4
    for k in poly:
        assert all(pts[k][d] in (lo[d], hi[d]) for d in range(3)), (pts[k], lo, hi)
# The mesh: the STL's vertices, scaled and translated as the scenario says.
s, t = walls[2].get("scale", 1.0), walls[2].get("translate", [0.0, 0.0, 0.0])
want = [tuple(float(v) * s + t[d] for d, v in enumerate(f)) for f in facets]
got = [pts[k] for poly in polys[7:] for k in poly]
assert len(got) == len(want)
for g, w in zip(got, want):
    assert max(abs(g[d] - w[d]) for d in range(3)) < 1e-12, (g, w)
PY
# The square reaches past the particles: every particle of the last frame projects inside it.
"$py" - "$out/ps" <<'PY' || fail "the plane's square does not cover the particles"
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1] + "/walls.vtp").getroot()
pts = [float(v) for v in root.find("PolyData/Piece/Points/DataArray").text.split()][:12]
ys, zs = pts[1::3], pts[2::3]
frame = ET.parse(sys.argv[1] + "/frames/frame_0001.vtp").getroot()
xyz = [float(v) for v in frame.find(".//Points/DataArray").text.split()]
for k in range(0, len(xyz), 3):
    assert min(ys) < xyz[k + 1] < max(ys) and min(zs) < xyz[k + 2] < max(zs), xyz[k:k + 3]
PY
# No walls: no walls.vtp.
printf '[scenario]\nname = "nowall"\nduration = 0.001\n[[species]]\nname = "a"\n[[particles.inline]]\nposition = [0.0, 0.0, 0.0]\nradius = 0.1\nspecies = "a"\n' >"$out/nowall.toml"
"$bin" run "$out/nowall.toml" --out "$out/nowall" -q >/dev/null || fail "nowall: exit $?"
[ ! -e "$out/nowall/walls.vtp" ] || fail "walls.vtp written for a scenario without walls"
echo ok
