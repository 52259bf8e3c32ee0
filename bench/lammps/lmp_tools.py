#!/usr/bin/env python3
"""Helpers of bench/compare_lammps.sh (standard library only).

  convert FINAL_CSV OUT_CSV OUT_DATA [HALF_YZ]
                                       electrodem final.csv -> electrodem particles.csv and a
                                       LAMMPS data file (atom_style hybrid sphere charge); with
                                       HALF_YZ the y-z box is [-HALF_YZ, HALF_YZ] (periodic)
  bed N OUT_CSV OUT_DATA               a settled FCC bed of N = 4 k^3 spheres in a y-z periodic
                                       box (prints the box's half width)
  check E_DIR LMP_LOG CSV STEPS        physics agreement before timing (exit 1 on failure)
  nftable OUT RC                       LAMMPS pair_style table file of the paper's near-field
                                       law (2.15) for the two types, cut-off RC
  table RESULTS_TSV                    markdown timing table
"""
import math
import re
import statistics
import sys

SPECIES = ["binder", "functionalizing", "substrate"]  # ids of bench/scenarios/*.toml
DENSITY = {0: 2000.0, 1: 5000.0}
QBAR = 100.0  # C/kg
DT = 1.0e-5


def mass(species, radius):
    # The same expression, in the same order, as ParticleStore::add.
    return DENSITY[species] * (4.0 / 3.0) * math.pi * radius * radius * radius


def read_final(path):
    rows = []
    with open(path) as f:
        header = f.readline().strip().split(",")
        for line in f:
            if line.strip():
                rows.append(dict(zip(header, line.strip().split(","))))
    return rows


def convert(final_csv, out_csv, out_data, half_yz=None):
    """half_yz: the y and z box is [-half_yz, half_yz] (periodic there), else shrink-wrapped."""
    rows = read_final(final_csv)
    with open(out_csv, "w") as f:
        f.write("x,y,z,radius,species,vx,vy,vz,wx,wy,wz\n")
        for r in rows:
            f.write(",".join([r["x"], r["y"], r["z"], r["radius"], SPECIES[int(r["species"])],
                              r["vx"], r["vy"], r["vz"], r["wx"], r["wy"], r["wz"]]) + "\n")
    xs = [float(r["x"]) for r in rows]
    ys = [float(r["y"]) for r in rows]
    zs = [float(r["z"]) for r in rows]
    pad = 0.5
    with open(out_data, "w") as f:
        f.write("electrodem packing %s (bench/lammps/lmp_tools.py)\n\n" % final_csv)
        f.write("%d atoms\n2 atom types\n\n" % len(rows))
        f.write("%.17g %.17g xlo xhi\n" % (min(-2.5, min(xs) - pad), max(xs) + pad))
        if half_yz is not None:
            h = float(half_yz)
            f.write("%.17g %.17g ylo yhi\n" % (-h, h))
            f.write("%.17g %.17g zlo zhi\n\n" % (-h, h))
        else:
            f.write("%.17g %.17g ylo yhi\n" % (min(ys) - pad, max(ys) + pad))
            f.write("%.17g %.17g zlo zhi\n\n" % (min(zs) - pad, max(zs) + pad))
        f.write("Atoms # hybrid\n\n")
        for i, r in enumerate(rows):
            sp = int(r["species"])
            rad = float(r["radius"])
            q = QBAR * mass(sp, rad)
            f.write("%d %d %s %s %s %.17g %.17g %.17g\n" %
                    (i + 1, sp + 1, r["x"], r["y"], r["z"], 2.0 * rad, DENSITY[sp], q))
        f.write("\nVelocities\n\n")
        for i, r in enumerate(rows):
            f.write("%d %s %s %s %s %s %s\n" % (i + 1, r["vx"], r["vy"], r["vz"], r["wx"], r["wy"],
                                                r["wz"]))


def bed(n_total, out_csv, out_data, radius=0.05, overlap=1e-5):
    """A settled-bed workload: n_total = 4 k^3 binder spheres on an FCC lattice (k cells per
    edge) whose neighbours overlap by `overlap` of a diameter, resting on the wall x = -2 in a
    y-z periodic box exactly k lattice constants wide, uncharged and at rest: every particle is
    in contact (12 neighbours inside, the wall below the first layer). The overlap is the one
    at which a contact carries about a particle's weight (Hertz, E = 5e10: delta ~ 1e-6 m), so
    the bed stays quasi-static over the timed steps. Prints the half width of the box."""
    k = round((int(n_total) / 4) ** (1.0 / 3.0))
    if 4 * k ** 3 != int(n_total):
        sys.exit("bed: N must be 4 k^3 (e.g. 32000 = 4 * 20^3, 256000 = 4 * 40^3), got %s" % n_total)
    a = 2.0 * math.sqrt(2.0) * radius * (1.0 - overlap)  # nearest neighbours at 2 r (1 - overlap)
    width = k * a
    basis = [(0.0, 0.0, 0.0), (0.0, 0.5, 0.5), (0.5, 0.0, 0.5), (0.5, 0.5, 0.0)]
    x0 = -2.0 + radius * (1.0 - overlap)
    rows = []
    for i in range(k):
        for j in range(k):
            for l in range(k):
                for b in basis:
                    rows.append((x0 + (i + b[0]) * a, -0.5 * width + (j + b[1] + 0.25) * a,
                                 -0.5 * width + (l + b[2] + 0.25) * a))
    with open(out_csv, "w") as f:
        f.write("x,y,z,radius,species,vx,vy,vz,wx,wy,wz\n")
        for x, y, z in rows:
            f.write("%.17g,%.17g,%.17g,%.17g,binder,0,0,0,0,0,0\n" % (x, y, z, radius))
    with open(out_data, "w") as f:
        f.write("electrodem settled bed, %d spheres (bench/lammps/lmp_tools.py bed)\n\n" % len(rows))
        f.write("%d atoms\n2 atom types\n\n" % len(rows))
        f.write("%.17g %.17g xlo xhi\n" % (-2.5, x0 + k * a + 1.0))
        f.write("%.17g %.17g ylo yhi\n" % (-0.5 * width, 0.5 * width))
        f.write("%.17g %.17g zlo zhi\n\n" % (-0.5 * width, 0.5 * width))
        f.write("Atoms # hybrid\n\n")
        for i, (x, y, z) in enumerate(rows):
            f.write("%d 1 %.17g %.17g %.17g %.17g %.17g 0\n" % (i + 1, x, y, z, 2.0 * radius,
                                                               DENSITY[0]))
        f.write("\nVelocities\n\n")
        for i in range(len(rows)):
            f.write("%d 0 0 0 0 0 0\n" % (i + 1))
    print("%.17g" % (0.5 * width))


def lammps_thermo(log):
    """{step: (time, ke, xcm)} from the thermo block of a LAMMPS log/screen output."""
    out, cols = {}, None
    for line in open(log):
        parts = line.split()
        if parts[:2] == ["Step", "Time"]:
            cols = parts
            continue
        if cols and parts and parts[0] == "Loop":
            cols = None
            continue
        if cols and len(parts) == len(cols):
            try:
                vals = [float(p) for p in parts]
            except ValueError:
                continue
            out[int(vals[0])] = (vals[1], vals[2], vals[3])
    return out


def electrodem_series(e_dir):
    """{step: (t, ke_translational, contacts + substrate_contacts)} from timeseries.csv, keyed
    by round(t / dt): electrodem's step count also counts the tiny shortened steps that land
    on output times (its time is t + dt accumulated), so its 'step' column drifts from t/dt."""
    out = {}
    with open(e_dir + "/timeseries.csv") as f:
        header = f.readline().strip().split(",")
        ix = {k: header.index(k) for k in
              ("step", "t", "ke_translational", "contacts", "substrate_contacts")}
        for line in f:
            p = line.strip().split(",")
            out[int(round(float(p[ix["t"]]) / DT))] = (float(p[ix["t"]]),
                                                        float(p[ix["ke_translational"]]),
                                       int(float(p[ix["contacts"]])) +
                                       int(float(p[ix["substrate_contacts"]])))
    return out


def electrodem_com(e_dir, masses):
    """[(t, xcm)] from the frames (VTP, ascii Points, particle order = input order)."""
    frames = []
    pvd = open(e_dir + "/frames.pvd").read()
    for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd):
        text = open(e_dir + "/" + f).read()
        m = re.search(r'<Points>\s*<DataArray[^>]*>([^<]*)</DataArray>', text)
        xyz = [float(v) for v in m.group(1).split()]
        x = xyz[0::3]
        frames.append((float(t), sum(mi * xi for mi, xi in zip(masses, x)) / sum(masses)))
    return frames


def check(e_dir, lmp_log, csv, steps):
    steps = int(steps)
    masses = []
    with open(csv) as f:
        header = f.readline().strip().split(",")
        for line in f:
            r = dict(zip(header, line.strip().split(",")))
            masses.append(mass(SPECIES.index(r["species"]), float(r["radius"])))
    lmp = lammps_thermo(lmp_log)
    ser = electrodem_series(e_dir)
    first = min([s for s, v in ser.items() if v[2] > 0], default=None)
    t_first = first * DT if first else float("inf")
    print("first contact in electrodem at step %s (t = %.5g s; contacts and substrate_contacts "
          "of timeseries.csv)" % (first, t_first))
    ok = True
    # 1. Centre of mass before the first contact: free flight + field + gravity, the same
    #    operations in both codes, so agreement to round-off; demanded: 1e-6 relative.
    rows = []
    for t, xe in electrodem_com(e_dir, masses):
        step = int(round(t / DT))
        if step not in lmp or step >= (first or steps + 1):
            continue
        xl = lmp[step][2]
        rel = abs(xe - xl) / abs(xl)
        rows.append((step, t, xe, xl, rel))
        ok &= rel < 1e-6
    print("\n| step | t [s] | COM x electrodem [m] | COM x LAMMPS [m] | rel. diff |")
    print("|---:|---:|---:|---:|---:|")
    for r in rows:
        print("| %d | %.5f | %.12f | %.12f | %.1e |" % r)
    if not rows:
        print("no common COM sample before the first contact")
        ok = False
    # 2. Kinetic energy at 10 times of the run. Before the first contact it must agree to 1e-6
    #    relative; after it, contact sequences diverge (chaos, and the two codes differ in the
    #    order of floating-point sums), so only a statistical agreement is meaningful. The
    #    KE is then a sum over many particles whose bounces decorrelate; we accept 5% (a
    #    relative standard error ~ 1/sqrt(N_bounced) of a few % for hundreds of particles).
    print("\n| step | t [s] | KE electrodem [J] | KE LAMMPS [J] | rel. diff | tolerance |")
    print("|---:|---:|---:|---:|---:|---:|")
    for k in range(1, 11):
        step = steps * k // 10
        if step not in lmp or step not in ser:
            continue
        ke_e, ke_l = ser[step][1], lmp[step][1]
        rel = abs(ke_e - ke_l) / abs(ke_l)
        tol = 1e-6 if step < (first or steps + 1) else 0.05
        ok &= rel < tol
        print("| %d | %.5f | %.10g | %.10g | %.2e | %g |" % (step, step * DT, ke_e, ke_l, rel, tol))
    print("\nphysics agreement: %s" % ("PASS" if ok else "FAIL"))
    return 0 if ok else 1


# Near field of the workload: the paper's (2.15) with the mass basis, abar1 = 0.5, beta1 = 1,
# abar2 = 0.01, beta2 = 2, F = m_i m_j (0.5 / d - 0.01 / d^2) attractive. LAMMPS' table force
# is positive when repulsive, so F_table = -F; E_table = -int F from d to RC (0 at RC).
NF_RADIUS = {0: 0.05, 1: 0.2}  # one radius per type in the workload
NF_POINTS = 20000
NF_RMIN = 0.02  # below any centre distance of the run (smallest pair: 2 x 0.05 m touching)


def nftable(out, rc):
    rc = float(rc)
    with open(out, "w") as f:
        f.write("# near-field law (2.15) of bench/compare_lammps.sh (lmp_tools.py nftable)\n")
        for a in (0, 1):
            for b in (a, 1):
                mm = mass(a, NF_RADIUS[a]) * mass(b, NF_RADIUS[b])
                f.write("\nNF_%d_%d\nN %d R %.17g %.17g\n\n" % (a + 1, b + 1, NF_POINTS, NF_RMIN, rc))
                for k in range(NF_POINTS):
                    r = NF_RMIN + (rc - NF_RMIN) * k / (NF_POINTS - 1)
                    force = -mm * (0.5 / r - 0.01 / (r * r))
                    energy = mm * (0.5 * math.log(r / rc) + 0.01 / r - 0.01 / rc)
                    f.write("%d %.17g %.17g %.17g\n" % (k + 1, r, energy, force))


def table(tsv):
    """Rows 'code workload n steps par wall rss'; an electrodem workload NAME@VARIANT is
    compared with LAMMPS' NAME (e.g. nearfield_all@tree against nearfield_all)."""
    runs = {}
    for line in open(tsv):
        code, work, n, steps, par, wall, rss = line.split()
        runs.setdefault((code, work, int(n), int(steps), int(par)), []).append(
            (float(wall), int(rss)))
    med = {k: (statistics.median(w for w, _ in v), max(r for _, r in v), len(v))
           for k, v in runs.items()}
    print("| code | workload | N | steps | threads/ranks | runs | median wall [s] | "
          "particle-steps/s | peak RSS [MiB] | electrodem/LAMMPS time |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for k in sorted(med, key=lambda k: (k[1].split("@")[0], k[2], k[4], k[0], k[1])):
        code, work, n, steps, par = k
        wall, rss, cnt = med[k]
        other = med.get(("lammps", work.split("@")[0], n, steps, par))
        ratio = "%.2f" % (wall / other[0]) if code == "electrodem" and other else ""
        print("| %s | %s | %d | %d | %d | %d | %.3f | %.3g | %.1f | %s |" %
              (code, work, n, steps, par, cnt, wall, n * steps / wall, rss / 1024.0, ratio))


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "convert":
        convert(*args)
    elif cmd == "bed":
        bed(*args)
    elif cmd == "check":
        sys.exit(check(*args))
    elif cmd == "nftable":
        nftable(*args)
    elif cmd == "table":
        table(*args)
    else:
        sys.exit("unknown command " + cmd)
