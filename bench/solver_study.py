#!/usr/bin/python3
"""Whole-run solver study (BENCHMARKS.md "Implicit solver"): runs the CLI on a
scenario under integrator variants and thread counts, repeats each, and reports medians of the
wall time with steps, sweeps per step, restarts and the final dt; with --reference, also the
final-state error of each variant against a reference run (cluster counts at the frame times,
centre of mass of each species, kinetic energy), for the cost-accuracy comparison.

  bench/solver_study.py timing   --scenario S --variant NAME='k=v;k=v' ... [--threads 1,2] [--reps 3]
  bench/solver_study.py accuracy --scenario S --reference NAME='...' --variant NAME='...' ...

A variant's value is a ';'-separated list of --set overrides; '@FILE;' first runs FILE instead
of --scenario (e.g. the explicit copy bench/scenarios/example4_explicit.toml). Every run goes to
OUT/NAME_tT_rR (default OUT out/solver_study); a finished run is reused unless --fresh, so an
interrupted study resumes. Writes OUT/STUDY.md (the table), OUT/STUDY_dt.csv and, with
gnuplot, OUT/STUDY_dt.png (dt against t per variant, as the paper's Fig. 13). Uses only the
standard library (Debian's /usr/bin/python3)."""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(ROOT, "build", "release", "apps", "electrodem")


def parse_variant(text):
    name, _, spec = text.partition("=")
    if not name or not _:
        sys.exit(f"solver_study: --variant {text!r}: expected NAME='k=v;k=v'")
    scenario, sets = None, []
    for part in filter(None, spec.split(";")):
        if part.startswith("@"):
            scenario = part[1:]
        else:
            sets.append(part)
    return name, scenario, sets


def run_one(out, scenario, sets, threads, fresh):
    """Runs the CLI once (or reuses a finished run); returns its measurements."""
    done = os.path.join(out, "study.json")
    if not fresh and os.path.exists(done):
        with open(done) as f:
            return json.load(f)
    cmd = [CLI, "run", scenario, "--out", out, "-q"]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    if os.path.exists(out):
        subprocess.run(["rm", "-rf", out], check=True)
    start = time.monotonic()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - start
    if proc.returncode != 0:
        sys.exit(f"solver_study: {' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
    m = measure(out)
    m["wall_s"] = wall
    m["command"] = f"OMP_NUM_THREADS={threads} " + " ".join(cmd)
    with open(done, "w") as f:
        json.dump(m, f)
    return m


def measure(out):
    with open(os.path.join(out, "run.json")) as f:
        run = json.load(f)
    rows = list(csv.DictReader(open(os.path.join(out, "timeseries.csv"))))
    duration = float(run["simulated_time_s"])
    frames = [duration * k / 7 for k in range(1, 8)]
    clusters, big = [], []
    for ft in frames:  # the row of the step that landed on the frame time (§12.10)
        row = min(rows, key=lambda r: abs(float(r["t"]) - ft))
        clusters.append(int(row["clusters"]))
        big.append(int(row["clusters_ge20"]))
    sweeps = sum(int(r["sweeps"]) for r in rows)
    final = list(csv.DictReader(open(os.path.join(out, "final.csv"))))
    com, mass = {}, {}
    for p in final:
        s = p["species"]
        r = float(p["radius"])
        # Centre of mass per species; equal density within a species, so volume weights do.
        w = r ** 3
        c = com.setdefault(s, [0.0, 0.0, 0.0])
        for k, ax in enumerate("xyz"):
            c[k] += w * float(p[ax])
        mass[s] = mass.get(s, 0.0) + w
    for s in com:
        com[s] = [v / mass[s] for v in com[s]]
    last = rows[-1]
    ke = float(last["ke_translational"]) + float(last["ke_rotational"])
    return {
        "steps": int(run["steps"]),
        "restarts": int(run["restarts"]),
        "sweeps": sweeps,
        # The step size at the end: the median over the last tenth of the steps (the very last
        # step is shortened to land on the end time, §12.10).
        "final_dt": statistics.median(float(r["dt"]) for r in rows[-max(1, len(rows) // 10):]),
        "max_eps": max(float(r["largest_eps"]) for r in rows),
        "clusters": clusters,
        "clusters_ge20": big,
        "com": com,
        "ke": ke,
        "dt": [(float(r["t"]), float(r["dt"])) for r in rows],
    }


def error_against(m, ref):
    """Final-state error of a run against the reference: the largest centre-of-mass distance
    over the species [m], the relative kinetic-energy error, and how many of the 7 frame times
    have another cluster count (all clusters / clusters of >= 20)."""
    com = max(math.dist(m["com"][s], ref["com"][s]) for s in ref["com"])
    ke = abs(m["ke"] - ref["ke"]) / ref["ke"]
    clusters = sum(a != b for a, b in zip(m["clusters"], ref["clusters"]))
    big = sum(a != b for a, b in zip(m["clusters_ge20"], ref["clusters_ge20"]))
    return com, ke, clusters, big


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("mode", choices=["timing", "accuracy"])
    ap.add_argument("--scenario", default="scenarios/example4_field_ionization.toml")
    ap.add_argument("--variant", action="append", default=[], required=True)
    ap.add_argument("--reference")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", default="out/solver_study")
    ap.add_argument("--name", default="study")
    ap.add_argument("--fresh", action="store_true")
    a = ap.parse_args()
    os.chdir(ROOT)
    os.makedirs(a.out, exist_ok=True)
    threads = [int(t) for t in a.threads.split(",")]
    variants = [parse_variant(v) for v in a.variant]
    lines, dt_rows, commands = [], [], set()
    ref = None
    if a.mode == "accuracy":
        if not a.reference:
            sys.exit("solver_study: accuracy needs --reference NAME='...'")
        rname, rscn, rsets = parse_variant(a.reference)
        ref = run_one(os.path.join(a.out, f"{rname}_ref"), rscn or a.scenario, rsets, threads[0],
                      a.fresh)
        lines.append(f"Reference `{rname}`: {ref['command']} ({ref['wall_s']:.1f} s, "
                     f"{ref['steps']} steps); clusters at 1/7 ... 1 of the duration "
                     f"{ref['clusters']}, of >= 20: {ref['clusters_ge20']}, KE {ref['ke']:.6g} J")
        lines.append("")
        lines.append("| variant | threads | wall s (median) | steps | sweeps/step | restarts | "
                     "final dt | COM error m | KE error | frames with other cluster count "
                     "(all / >= 20) |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|")
    else:
        lines.append("| variant | threads | wall s (median of %d) | min-max | steps | sweeps/step "
                     "| restarts | dt at end | max eps | clusters >= 20 at 1/7 ... 1 |" % a.reps)
        lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for name, scn, sets in variants:
        for t in threads:
            runs = [run_one(os.path.join(a.out, f"{name}_t{t}_r{r}"), scn or a.scenario, sets, t,
                            a.fresh) for r in range(a.reps)]
            walls = [r["wall_s"] for r in runs]
            commands.add(runs[0]["command"])
            m = runs[0]
            per = m["sweeps"] / m["steps"]
            if a.mode == "accuracy":
                com, ke, cl, big = error_against(m, ref)
                lines.append(f"| {name} | {t} | {statistics.median(walls):.1f} | {m['steps']} | "
                             f"{per:.2f} | {m['restarts']} | {m['final_dt']:.3g} | {com:.3g} | "
                             f"{ke:.2e} | {cl} / {big} |")
            else:
                lines.append(f"| {name} | {t} | {statistics.median(walls):.1f} | "
                             f"{min(walls):.1f}-{max(walls):.1f} | {m['steps']} | {per:.2f} | "
                             f"{m['restarts']} | {m['final_dt']:.3g} | {m['max_eps']:.4f} | "
                             f"{' '.join(map(str, m['clusters_ge20']))} |")
            if t == threads[0]:
                dt_rows.append((name, m["dt"]))
    lines.append("")
    lines.append("Commands: " + "; ".join(sorted(commands)))
    text = "\n".join(lines) + "\n"
    print(text)
    with open(os.path.join(a.out, f"{a.name}.md"), "w") as f:
        f.write(text)
    dtfile = os.path.join(a.out, f"{a.name}_dt.csv")
    with open(dtfile, "w") as f:
        for name, series in dt_rows:
            f.write(f"# {name}\n")
            for t, dt in series:
                f.write(f"{t},{dt}\n")
            f.write("\n\n")
    plot = os.path.join(a.out, f"{a.name}_dt.png")
    gp = (f"set terminal pngcairo size 900,520 noenhanced; set output '{plot}'; set datafile separator ',';"
          "set logscale y; set xlabel 't [s]'; set ylabel 'dt [s]'; set key bottom right;"
          'set title "time step against time (the paper\'s Fig. 13: dt_0 = 2.5e-6 rising to '
          'dt_max = 2.5e-4 and staying there)";'
          f"plot for [k=0:{len(dt_rows) - 1}] '{dtfile}' index k using 1:2 with lines "
          f"title word('{' '.join(n for n, _ in dt_rows)}', k+1)")
    if subprocess.run(["which", "gnuplot"], capture_output=True).returncode == 0:
        subprocess.run(["gnuplot", "-e", gp], check=False)
        print(f"dt plot: {plot}")


if __name__ == "__main__":
    main()
