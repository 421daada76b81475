#!/usr/bin/env python3
"""Lambert's exact view factors beside NIST View3D on the benchmark family.

For each scene of bench/view_factor_scenes.py: the .vs3 file is written once and given to both
tools, View3D at eps=1e-6 (one thread; it has no others) and `lambert formfactor FILE.vs3
--tolerance T` (the default method for .vs3 input, hemisphere) on 1 thread and on all cores.
The files say encl=0, so that View3D leaves its rows as computed (with encl=1 it scales each
row of a closed room to sum to 1, which hides what a covered facet does not see).
Printed per scene: facets, seconds and peak memory of each run, the per-core ratio (View3D's
time / Lambert's on one thread), and Lambert's rows against View3D's: the largest difference of
an entry and of a row sum. View3D is not a reference (it leaks at touching surfaces); the tests
check Lambert against independent estimates.

View3D is GPL-3 and not part of Lambert: build it outside the project (CMake, from
github.com/jasondegraw/View3D) and pass --view3d PATH. Without it, Lambert's figures alone.

  bench/bench_view3d.py --view3d ~/View3D/build/src/view3d [--scenes room,urban] [--scaling]

--scaling times urban blocks of about 1k ... 20k facets on all cores (View3D only up to
--view3d-max facets) and prints the slope of log time against log facets.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import view_factor_scenes as family  # noqa: E402

FAMILY = ["box-in-box", "room", "urban", "fins", "louvres"]


def run(cmd, log, cwd=None):
    """Runs cmd; returns (wall seconds, peak resident MB, or None without GNU time). Its output
    goes to log. (The peak comes from /usr/bin/time: a rusage of the forked child would count
    this script's own pages.)"""
    timed = os.access("/usr/bin/time", os.X_OK)
    peak = log + ".peak"
    full = ["/usr/bin/time", "-f", "%M", "-o", peak] + cmd if timed else cmd
    t0 = time.perf_counter()
    with open(log, "w") as out:
        status = subprocess.call(full, stdout=out, stderr=subprocess.STDOUT, cwd=cwd)
    seconds = time.perf_counter() - t0
    if status != 0:
        sys.exit(f"bench_view3d: {' '.join(cmd)} failed (status {status}); see {log}")
    if not timed:
        return seconds, None
    with open(peak) as f:
        return seconds, int(f.read().split()[-1]) / 1024.0


def read_mtx(path, n):
    rows = [dict() for _ in range(n)]
    with open(path) as f:
        header = f.readline()
        dense = "array" in header
        line = f.readline()
        while line.startswith("%"):
            line = f.readline()
        if dense:
            for j in range(n):
                for i in range(n):
                    v = float(f.readline())
                    if v != 0.0:
                        rows[i][j] = v
        else:
            for line in f:
                i, j, v = line.split()
                rows[int(i) - 1][int(j) - 1] = float(v)
    return rows


def read_view3d(path, n):
    """View3D's output (list=0): a header line, the areas, n rows of F, the emissivities."""
    with open(path) as f:
        f.readline()
        values = [float(x) for x in f.read().split()]
    rows = []
    for i in range(n):
        row = values[n + i * n : n + (i + 1) * n]
        rows.append({j: v for j, v in enumerate(row) if v != 0.0})
    return rows


def facet_rows(mtx, csv_path, vs3_path, n):
    """Lambert's patch rows gathered into the file's facets (a facet that T-junctions made a
    polygon is meshed as several patches): F_GH = sum over i in G, j in H of A_i F_ij / A_G."""
    names, seen = [], {}
    with open(vs3_path) as f:
        for line in f:
            if line.startswith("S "):
                name = line.split()[9]
                seen[name] = seen.get(name, 0) + 1
                names.append(name if seen[name] == 1 else f"{name}#{seen[name]}")
    facet = {name: k for k, name in enumerate(names)}
    with open(csv_path) as f:
        patches = [(facet[r["surface"]], float(r["area"])) for r in csv.DictReader(f)]
    rows = read_mtx(mtx, len(patches))
    out = [dict() for _ in range(n)]
    area = [0.0] * n
    for (g, a), row in zip(patches, rows):
        area[g] += a
        for j, v in row.items():
            h = patches[j][0]
            out[g][h] = out[g].get(h, 0.0) + a * v
    return [{h: v / area[g] for h, v in row.items()} for g, row in enumerate(out)]


def compare(lam, v3d):
    entry = max(abs(lam[i].get(j, 0.0) - v3d[i].get(j, 0.0)) for i in range(len(lam)) for j in set(lam[i]) | set(v3d[i]))
    rowsum = max(abs(sum(a.values()) - sum(b.values())) for a, b in zip(lam, v3d))
    return entry, rowsum


def scene(name, size, work, args, with_view3d):
    path = os.path.join(work, f"{name}-{size}.vs3")
    s = family.SCENES[name](size)
    s.write(path, closure=False)  # View3D's raw rows, not scaled to sum to 1 in closed rooms
    n = len(s.surfaces)
    rec = {"scene": name, "size": size, "facets": n, "enclosed": s.enclosed}
    lam = [args.lambert, "formfactor", path, "--tolerance", str(args.tolerance), "-q"]
    for threads in args.threads:
        out = os.path.join(work, f"{name}-{size}.t{threads}.mtx")
        sec, mb = run(lam + ["--threads", str(threads), "-o", out, "--csv", out + ".csv"], out + ".log")
        rec[f"lambert_{threads}t_s"], rec[f"lambert_{threads}t_mb"] = round(sec, 2), mb and round(mb, 1)
    if with_view3d:
        out = os.path.join(work, f"{name}-{size}.view3d.txt")
        # View3D writes View3D.log into its working directory: run it in the work directory
        sec, mb = run([args.view3d, os.path.basename(path), os.path.basename(out)], out + ".log", cwd=work)
        rec["view3d_s"], rec["view3d_mb"] = round(sec, 2), mb and round(mb, 1)
        one = rec.get("lambert_1t_s")
        if one:
            rec["per_core_ratio"] = round(sec / one, 2)
        first = os.path.join(work, f"{name}-{size}.t{args.threads[0]}.mtx")
        lam_rows = facet_rows(first, first + ".csv", path, n)
        rec["max_entry_diff"], rec["max_rowsum_diff"] = (float(f"{x:.3g}") for x in compare(lam_rows, read_view3d(out, n)))
    return rec


def show(rec, threads):
    cells = [f"{rec['scene']:>10} {rec['size']:>3} {rec['facets']:>6}"]
    for t in threads:
        cells.append(f"{rec[f'lambert_{t}t_s']:>8.2f} s {rec[f'lambert_{t}t_mb'] or 0:>6.0f} MB")
    if "view3d_s" in rec:
        cells.append(f"{rec['view3d_s']:>8.2f} s {rec['view3d_mb'] or 0:>6.0f} MB")
        if "per_core_ratio" in rec:
            cells.append(f"{rec['per_core_ratio']:>6.2f}x")
        cells.append(f"{rec['max_entry_diff']:>9.2g} {rec['max_rowsum_diff']:>9.2g}")
    print("  ".join(cells), flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--view3d", help="View3D's executable (built outside the project)")
    p.add_argument("--lambert", default=os.path.join(HERE, "..", "build", "cli", "lambert"))
    p.add_argument("--scenes", default=",".join(FAMILY))
    p.add_argument("--tolerance", type=float, default=1e-4)
    p.add_argument("--threads", default=f"1,{os.cpu_count()}", help="Lambert's thread counts, comma separated (default 1,all)")
    p.add_argument("--scaling", action="store_true", help="urban blocks of 1k ... 20k facets")
    p.add_argument("--view3d-max", type=int, default=5000, help="in --scaling, View3D only up to this many facets")
    p.add_argument("--json", default=os.path.join(HERE, "..", "build", "bench_view3d.json"))
    p.add_argument("--work", help="keep the scenes and outputs here (default: a temporary directory)")
    args = p.parse_args()
    args.threads = sorted({int(t) for t in args.threads.split(",")})
    args.lambert = os.path.abspath(args.lambert)
    if args.view3d:
        args.view3d = os.path.abspath(args.view3d)
    if args.view3d and not os.access(args.view3d, os.X_OK):
        sys.exit(f"bench_view3d: error: --view3d {args.view3d} is not an executable")
    if not os.access(args.lambert, os.X_OK):
        sys.exit(f"bench_view3d: error: {args.lambert} is not built (scripts/build.sh)")

    work = os.path.abspath(args.work or tempfile.mkdtemp(prefix="lambert-view3d-"))
    os.makedirs(work, exist_ok=True)
    head = f"{'scene':>10} {'n':>3} {'facets':>6}  " + "  ".join(f"{'lambert ' + str(t) + ' thr':>20}" for t in args.threads)
    if args.view3d:
        head += f"  {'view3d 1 thr':>20}  {'ratio':>7} {'|dF| max':>9} {'|dsum|':>9}"
    print(f"tolerance {args.tolerance:g}; View3D eps=1e-6; ratio = View3D s / Lambert 1-thread s (per core)")
    print(head, flush=True)
    results = {"tolerance": args.tolerance, "threads": args.threads, "family": [], "scaling": []}
    for name in args.scenes.split(","):
        if name not in family.SCENES:
            sys.exit(f"bench_view3d: error: unknown scene {name} (one of {', '.join(FAMILY)})")
        rec = scene(name, family.DEFAULT_SIZE[name], work, args, bool(args.view3d))
        results["family"].append(rec)
        show(rec, args.threads)
    if args.scaling:
        print("\nscaling: urban blocks, Lambert on all cores")
        top = max(args.threads)
        sc_args = argparse.Namespace(**vars(args))
        sc_args.threads = [top]
        for size in (2, 3, 4, 6, 8, 10):
            facets = len(family.urban(size).surfaces)
            rec = scene("urban", size, work, sc_args, bool(args.view3d) and facets <= args.view3d_max)
            results["scaling"].append(rec)
            show(rec, [top])
        pts = [(math.log(r["facets"]), math.log(r[f"lambert_{top}t_s"])) for r in results["scaling"]]
        mx, my = sum(x for x, _ in pts) / len(pts), sum(y for _, y in pts) / len(pts)
        slope = sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)
        results["scaling_slope"] = round(slope, 3)
        print(f"slope of log time against log facets: {slope:.2f}")
    ratios = [r["per_core_ratio"] for r in results["family"] if "per_core_ratio" in r]
    if ratios:
        results["min_per_core_ratio"] = min(ratios)
        print(f"\nsmallest per-core ratio: {min(ratios):.2f} (target >= 5)")
    tmp = args.json + ".tmp"
    with open(tmp, "w") as f:
        json.dump(results, f, indent=2)
    os.replace(tmp, args.json)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
