#!/usr/bin/env python3
"""Strong scaling of `lambert formfactor` across MPI ranks on this machine, and a model for a cluster.

    python3 bench/bench_mpi.py [--lambert build/cli/lambert] [--scene cornell --max-edge 50] [--json bench_mpi.json]

Runs, on the same scene and seed: one process with 1 and with all threads, and mpirun -np K with
one thread per rank for K = 1, 2 (oversubscribed beyond the cores). Prints the wall times, the
speed-ups, the share of the run rank 0 spent waiting for the slowest rank and moving rows, and
checks that every run wrote the same bytes. Then `radiosity --solver jacobi` the same way (F's
rows stay on the ranks, B exchanged each sweep), the stochastic solvers (each rank shoots its
blocks of every pass's rays), the hierarchy (each rank refines and sweeps its run of the patches,
on a finer mesh: --hierarchy-max-edge), and a model, stated as one:

    T(K) = (per-row cost x rows) / (K x cores per node) + gathered bytes / bandwidth

with the per-row cost measured here (one thread) and scaled to a scene of N surfaces as the
rows' cost grows with what each row sees (measured here from two mesh sizes), for the sizes and
the bandwidth given (--model-rows, --model-nodes, --model-cores, --model-bandwidth).
"""

import argparse
import filecmp
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time


def run(cmd):
    start = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.monotonic() - start
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stderr}")
    return seconds, r.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lambert", default="build/cli/lambert")
    ap.add_argument("--scene", default="cornell")
    ap.add_argument("--max-edge", type=float, default=50)
    ap.add_argument("--small-max-edge", type=float, default=100, help="a coarser mesh, for how the per-row cost grows with rows")
    ap.add_argument("--method", default="hybrid")
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--rays", type=float, default=4e7, help="the stochastic solvers' ray budget")
    ap.add_argument("--hierarchy-max-edge", type=float, default=20, help="the hierarchy's mesh (it takes seconds where F takes minutes)")
    ap.add_argument("--model-rows", type=float, default=1e5)
    ap.add_argument("--model-nodes", type=int, default=64)
    ap.add_argument("--model-cores", type=int, default=32, help="cores per node")
    ap.add_argument("--model-bandwidth", type=float, default=10e9, help="bytes/s into rank 0 (InfiniBand EDR is about 12e9)")
    ap.add_argument("--json")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    mpirun = ["mpirun", "--allow-run-as-root", "--oversubscribe"]
    work = tempfile.mkdtemp(prefix="bench-mpi-")
    base = [args.lambert, "formfactor", args.scene, "--max-edge", str(args.max_edge), "--method", args.method]
    results = {"scene": args.scene, "max_edge": args.max_edge, "method": args.method, "cores": cores, "runs": []}

    def record(name, seconds, stderr, out):
        m = re.search(r"(\d+) patches, method .* storage, (\d+) entries", stderr)
        entry = {"run": name, "seconds": seconds, "patches": int(m.group(1)) if m else None, "entries": int(m.group(2)) if m else None,
                 "output": out}
        w = re.search(r"waited ([\d.]+) s for the slowest, then (?:gathered ([\d.e+]+) MB of rows in ([\d.]+) s"
                      r"|(?:wrote|summed) them as the ranks streamed them, ([\d.e+]+) MB received in ([\d.]+) s)", stderr)
        if w:
            streamed = w.group(4) is not None
            entry.update(wait_seconds=float(w.group(1)), gathered_mb=float(w.group(4) if streamed else w.group(2)),
                         transfer_seconds=float(w.group(5) if streamed else w.group(3)), streamed=streamed)
        results["runs"].append(entry)
        return entry

    one = record("1 process, 1 thread", *run(base + ["--threads", "1", "-o", f"{work}/t1.mtx"]), f"{work}/t1.mtx")
    record(f"1 process, {cores} threads", *run(base + ["--threads", str(cores), "-o", f"{work}/t{cores}.mtx"]), f"{work}/t{cores}.mtx")
    for k in [int(x) for x in args.ranks.split(",")]:
        record(f"mpirun -np {k}, 1 thread each", *run(mpirun + ["-np", str(k)] + base + ["--threads", "1", "-o", f"{work}/r{k}.mtx"]),
               f"{work}/r{k}.mtx")
    same = all(filecmp.cmp(one["output"], r["output"], shallow=False) for r in results["runs"])
    results["same_bytes"] = same

    print(f"{args.scene} --max-edge {args.max_edge}, method {args.method}, {one['patches']} patches, {cores} cores")
    print(f"{'run':32} {'seconds':>8} {'speed-up':>9} {'waited':>8} {'moved':>9} {'in':>7}")
    for r in results["runs"]:
        r["speedup"] = one["seconds"] / r["seconds"]
        extra = ""
        if "wait_seconds" in r:
            r["communication_share"] = r["transfer_seconds"] / r["seconds"]
            r["imbalance_share"] = r["wait_seconds"] / r["seconds"]
            extra = f" {r['wait_seconds']:7.3f}s {r['gathered_mb']:7.1f}MB {r['transfer_seconds']:6.3f}s"
        print(f"{r['run']:32} {r['seconds']:8.2f} {r['speedup']:8.2f}x{extra}")
    print(f"every run wrote the same bytes: {same}")
    print("(a patch matrix is streamed to rank 0 as it writes: 'moved' includes writing the text)")

    # radiosity --solver jacobi: F's rows stay on the ranks, which exchange B each sweep.
    solve_base = [args.lambert, "radiosity", args.scene, "--max-edge", str(args.max_edge), "--method", args.method,
                  "--solver", "jacobi", "--tol", "1e-9", "--threads", "1"]
    solves = []
    for k in [0] + [int(x) for x in args.ranks.split(",")]:
        out = f"{work}/solve{k}"
        cmd = (mpirun + ["-np", str(k)] if k else []) + solve_base + ["-o", out]
        seconds, stderr = run(cmd)
        m = re.search(r"solver jacobi: converged after (\d+) iterations, residual \S+, ([\d.]+) s \(form factors ([\d.]+) s\)", stderr)
        solves.append({"run": f"mpirun -np {k}, 1 thread each" if k else "1 process, 1 thread", "seconds": seconds,
                       "sweeps": int(m.group(1)), "solve_seconds": float(m.group(2)), "form_factor_seconds": float(m.group(3)),
                       "on_ranks": "solver jacobi on the ranks' rows" in stderr, "output": f"{out}/patches.csv"})
    same_solution = all(filecmp.cmp(solves[0]["output"], r["output"], shallow=False) for r in solves)
    results["radiosity_jacobi"] = {"runs": solves, "same_bytes": same_solution}
    print(f"\nradiosity --solver jacobi --tol 1e-9 ({solves[0]['sweeps']} sweeps), F's rows kept on the ranks:")
    print(f"{'run':32} {'seconds':>8} {'speed-up':>9} {'F':>8} {'solve':>8}")
    for r in solves:
        r["speedup"] = solves[0]["seconds"] / r["seconds"]
        print(f"{r['run']:32} {r['seconds']:8.2f} {r['speedup']:8.2f}x {r['form_factor_seconds']:7.2f}s {r['solve_seconds']:7.3f}s")
    print(f"every run wrote the same patches.csv: {same_solution}; each sweep exchanges {24 * one['patches'] / 1e3:.1f} kB (24 bytes a patch)")

    # The stochastic solvers: each rank shoots its blocks of every pass's rays; tallies summed.
    stochastic = {}
    for solver in ("stochastic-jacobi", "random-walk"):
        runs = []
        cmd = [args.lambert, "radiosity", args.scene, "--max-edge", str(args.max_edge), "--solver", solver, "--rays", str(int(args.rays))]
        for name, launch, threads in [("1 process, 1 thread", [], 1), (f"1 process, {cores} threads", [], cores)] + \
                [(f"mpirun -np {k}, 1 thread each", mpirun + ["-np", str(k)], 1) for k in [int(x) for x in args.ranks.split(",")]]:
            out = f"{work}/{solver}-{len(runs)}"
            seconds, _ = run(launch + cmd + ["--threads", str(threads), "-o", out, "-q"])
            runs.append({"run": name, "seconds": seconds, "output": f"{out}/patches.csv"})
        same_rays = all(filecmp.cmp(runs[0]["output"], r["output"], shallow=False) for r in runs)
        stochastic[solver] = {"runs": runs, "same_bytes": same_rays}
        print(f"\nradiosity --solver {solver} --rays {args.rays:g}, each rank its blocks of every pass's rays:")
        for r in runs:
            r["speedup"] = runs[0]["seconds"] / r["seconds"]
            print(f"{r['run']:32} {r['seconds']:8.2f} {r['speedup']:8.2f}x")
        print(f"every run wrote the same patches.csv: {same_rays}")
    results["stochastic"] = stochastic

    # The hierarchy: each rank refines and sweeps its run of the patches; splits shared after each
    # pass, B after each sweep. timings.json holds rank 0's solve time, memory and exchanges.
    runs = []
    cmd = [args.lambert, "radiosity", args.scene, "--max-edge", str(args.hierarchy_max_edge), "--solver", "hierarchical"]
    for name, launch, threads in [("1 process, 1 thread", [], 1), (f"1 process, {cores} threads", [], cores)] + \
            [(f"mpirun -np {k}, 1 thread each", mpirun + ["-np", str(k)], 1) for k in [int(x) for x in args.ranks.split(",")]]:
        out = f"{work}/hierarchical-{len(runs)}"
        seconds, stderr = run(launch + cmd + ["--threads", str(threads), "-o", out])
        with open(f"{out}/timings.json") as f:
            t = json.load(f)
        with open(f"{out}/solution.json") as f:
            solution = json.load(f)
        m = re.search(r"(\d+) patches, (\d+) leaf elements", stderr)
        ranks_info = t.get("ranks", {})
        runs.append({"run": name, "seconds": seconds, "solve_seconds": t["seconds"]["solve"], "patches": int(m.group(1)),
                     "leaves": int(m.group(2)), "elements": solution["hierarchical"]["nodes"]["elements"],
                     "links": solution["hierarchical"]["links"]["total"], "sweeps": solution["iterations"], "hierarchy_bytes_rank0": t["memory_bytes"]["hierarchy"],
                     "exchange_seconds_rank0": ranks_info.get("exchange_seconds", 0.0),
                     "exchange_bytes_rank0": ranks_info.get("exchange_bytes_received", 0.0), "output": out})
    same_hierarchy = all(filecmp.cmp(f"{runs[0]['output']}/{f}", f"{r['output']}/{f}", shallow=False)
                         for r in runs for f in ("patches.csv", "elements.csv", "solution.json"))
    results["hierarchical"] = {"max_edge": args.hierarchy_max_edge, "runs": runs, "same_bytes": same_hierarchy}
    print(f"\nradiosity --solver hierarchical, --max-edge {args.hierarchy_max_edge:g} ({runs[0]['patches']} patches, {runs[0]['leaves']} leaves),"
          f" each rank its run of the patches:")
    print(f"{'run':32} {'seconds':>8} {'solve':>8} {'speed-up':>9} {'exchanges':>10} {'received':>9} {'hierarchy':>10}")
    for r in runs:
        r["solve_speedup"] = runs[0]["solve_seconds"] / r["solve_seconds"]
        r["exchange_share"] = r["exchange_seconds_rank0"] / r["solve_seconds"]
        print(f"{r['run']:32} {r['seconds']:8.2f} {r['solve_seconds']:7.2f}s {r['solve_speedup']:8.2f}x {r['exchange_seconds_rank0']:9.3f}s"
              f" {r['exchange_bytes_rank0'] / 1e6:7.2f}MB {r['hierarchy_bytes_rank0'] / 1e6:8.1f}MB")
    print(f"every run wrote the same patches.csv, elements.csv and solution.json: {same_hierarchy}")
    print("(speed-up of the solve, from rank 0's timings.json; 'exchanges' is rank 0's time in them, the wait for the slower rank included)")

    # The model. Per-row cost at one thread, here, at two sizes: cost(n) ~ n^alpha.
    small = run(base[:3] + ["--max-edge", str(args.small_max_edge), "--method", args.method, "--threads", "1", "-o", f"{work}/s.mtx"])
    m = re.search(r"(\d+) patches, method", small[1])
    n_small, t_small = int(m.group(1)), small[0]
    n_big, t_big = one["patches"], one["seconds"]
    per_row_small, per_row_big = t_small / n_small, t_big / n_big
    alpha = math.log(per_row_big / per_row_small) / math.log(n_big / n_small)
    N = args.model_rows
    per_row_N = per_row_big * (N / n_big) ** alpha
    ranks = args.model_nodes
    compute = per_row_N * N / (ranks * args.model_cores)
    # The rows streamed to rank 0: 24 bytes per stored entry (i, j, F, E), the entries per row
    # as stored here, scaled with the rows (a row sees a share of the scene).
    bytes_per_row = 24 * one["entries"] / n_big
    volume = bytes_per_row * (N / n_big) * N
    transfer = volume / args.model_bandwidth
    # Rank 0 formats every entry as text: the time per entry of the streamed run here.
    streamed = [r for r in results["runs"] if r.get("streamed")]
    per_entry_write = max(r["transfer_seconds"] for r in streamed) / one["entries"] if streamed else 0.0
    entries_N = one["entries"] / n_big * (N / n_big) * N
    writing = per_entry_write * entries_N
    results["model"] = {"rows": N, "nodes": ranks, "cores_per_node": args.model_cores, "bandwidth": args.model_bandwidth,
                        "per_row_seconds_measured": {str(n_small): per_row_small, str(n_big): per_row_big}, "alpha": alpha,
                        "per_row_seconds_model": per_row_N, "compute_seconds": compute, "streamed_bytes": volume,
                        "transfer_seconds": transfer, "entries": entries_N, "write_seconds_per_entry_measured": per_entry_write,
                        "write_seconds": writing, "total_seconds": compute + max(transfer, writing)}
    print(f"\nmodel (not a measurement): {N:.0f} surfaces on {ranks} nodes x {args.model_cores} cores, {args.model_bandwidth / 1e9:g} GB/s into rank 0")
    print(f"  per-row cost, 1 thread: {per_row_small * 1e3:.2f} ms at {n_small} rows, {per_row_big * 1e3:.2f} ms at {n_big}: grows as rows^{alpha:.2f}")
    print(f"  -> {per_row_N:.3g} s per row at {N:.0f}; compute {compute:.3g} s; rows streamed to rank 0: {volume / 1e9:.3g} GB in {transfer:.3g} s;"
          f" total {compute + transfer:.3g} s ({(compute + transfer) / 3600:.2g} h)")
    print(f"  rank 0 writes {entries_N:.3g} entries as text at {per_entry_write * 1e9:.0f} ns each (measured here): {writing:.3g} s, "
          f"which bounds F.mtx at that size: F.mtx is for inspection; --surfaces and radiosity --solver jacobi need no such file")
    per_rank = 16 * N * N / ranks
    results["model"].update(jacobi_rows_bytes_per_rank=per_rank, jacobi_exchange_bytes_per_sweep=24 * N)
    print(f"  radiosity --solver jacobi keeps the rows on the ranks: {per_rank / 1e9:.3g} GB of dense F and E per node, "
          f"{24 * N / 1e6:.3g} MB exchanged per sweep; no gather")
    # The hierarchy at N patches, linear in N (clustering keeps the links O(n): Smits, Arvo &
    # Greenberg 1994): links, memory and sweeps per patch as measured here with one process.
    h1 = runs[0]
    per_patch_seconds = h1["solve_seconds"] / h1["patches"]
    h_compute = per_patch_seconds * N / (ranks * args.model_cores)
    h_bytes = h1["hierarchy_bytes_rank0"] / h1["patches"] * N / ranks
    h_sweep_bytes = (24 * h1["elements"] + 8 * h1["patches"]) / h1["patches"] * N  # every rank receives every element's B
    h_exchange = h1["sweeps"] * h_sweep_bytes / args.model_bandwidth
    results["model"].update(hierarchy_compute_seconds=h_compute, hierarchy_bytes_per_node=h_bytes,
                            hierarchy_exchange_bytes_per_sweep=h_sweep_bytes, hierarchy_sweeps=h1["sweeps"], hierarchy_exchange_seconds=h_exchange)
    print(f"  radiosity --solver hierarchical, linear in N from {h1['patches']} patches here ({h1['links'] / h1['patches']:.0f} links a patch, "
          f"{h1['sweeps']} sweeps): {h_compute:.3g} s of compute, {h_bytes / 1e9:.3g} GB of hierarchy per node, "
          f"{h_sweep_bytes / 1e6:.3g} MB received by each rank per sweep, {h_exchange:.3g} s in all")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
