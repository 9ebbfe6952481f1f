#!/usr/bin/env python3
"""Distributed rendering against the process count (issue 8's benchmarks).

    /usr/bin/python3 Testing/Bench/bench_distributed.py --build build \\
        --out docs/distributed [--scenes engine,richtmyer_meshkov] \\
        [--np 1,2,3,4,6,8] [--rounds 3] [--repeat 3] [--size 512x512]

For each scene (Testing/Scenes/NAME.json) and process count K, it runs
`mpiexec -np K build/bin/apvRenderVolume --scene-file ...` (K = 1 runs the
single-process mapper without mpiexec) through three distributed paths:
packages sent as samples, packages sent as fragments, and whole images
through vtkPremultipliedCompositer. Runs are INTERLEAVED: round 1 runs every
(scene, K, path), then round 2, ...; a run's time is its median frame, and
the report gives the median over rounds with the range. It records what the
renderer reports: the split into sampling, exchange, compositing and gather
(the largest over processes), the fewest and most sampling seconds and
samples of one process (the paper's load-balance figure), the bytes
exchanged and gathered, the peak resident memory of the largest process,
CPU seconds of every process together, and the table build time (a run per
K with 64 depth slices, so that the build is long enough to time).

This machine has 2 cores: above 2 processes they share them, so wall times
grow with K while the work per process falls; the CPU seconds and the
per-process samples are the figures that carry over. A model (written out in
the report with its assumptions) extrapolates the wall time to 8-160
processes on a cluster from the measured per-process work and bytes.

Writes OUT/README.md, OUT/distributed.json and OUT/distributed.png.
"""

import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys

from atomic_write import save_figure, write_json, write_text

PATHS = [
    ("samples", "packages", "samples"),
    ("fragments", "packages", "fragments"),
    ("images", "images", "samples"),
]

KEYS = {
    "render-seconds-median": "frame",
    "sampling-seconds-min": "sampling_min",
    "sampling-seconds-max": "sampling_max",
    "exchange-seconds-max": "exchange",
    "compositing-seconds-max": "compositing",
    "gather-seconds-max": "gather",
    "bytes-exchanged": "bytes",
    "bytes-gathered": "gather_bytes",
    "samples": "samples",
    "samples-per-process-min": "samples_min",
    "samples-per-process-max": "samples_max",
    "peak-resident-mb-per-process-max": "rss_max",
    "peak-resident-mb": "rss_root",
    "cpu-seconds-all-processes": "cpu_all",
    "cpu-seconds-per-process-max": "cpu_max",
    "table-build-seconds-first-frame": "table",
    "compositing-path": "path",
}


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def run(o, scene, k, path, package, extra=()):
    out = os.path.join(o.tmp, f"{scene}-np{k}-{path}-{package}")
    cmd = [os.path.join(o.build, "bin", "apvRenderVolume"), "--scene-file",
           os.path.join(o.root, "Testing", "Scenes", scene + ".json"), "--size", o.size,
           "--repeat", str(o.repeat), "--output", out]
    if k > 1:
        cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-np", str(k)] + cmd + [
            "--compositing-path", path, "--package", package]
    cmd += list(extra)
    p = subprocess.run(["timeout", "--kill-after=10", "300"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr[-2000:]}")
    r = {"command": " ".join(cmd)}
    for line in p.stdout.splitlines():
        key, _, value = line.partition(": ")
        if key in KEYS:
            try:
                r[KEYS[key]] = float(value.split()[0])
            except ValueError:
                r[KEYS[key]] = value.strip()
    return r


def median_range(values):
    return statistics.median(values), min(values), max(values)


def model(results, scene, size):
    """Wall time at K processes on a cluster, from the work measured here.

    Assumptions (stated in the report):
    - one single-threaded process per core, cores of equal speed;
    - sampling and compositing work: the CPU seconds measured at K = 2
      (one thread per process, one process per core, no sharing), divided
      evenly, times the load imbalance (most samples of one process over
      the mean) measured at the largest K here, held beyond it;
    - the bytes exchanged per frame grow with K as the least-squares line
      through the measured K >= 2, each process sending its share;
    - the network: 10 GB/s per process and 2 microseconds per message, K
      messages per process per exchange; the gather of W x H x 24 bytes
      into the root's link;
    - the rest of a frame (the collective checks, the root's drawing of the
      image): what the measured K = 2 frame took beyond its four phases,
      constant in K.
    """
    beta, alpha = 10e9, 2e-6
    width, height = (int(v) for v in size.split("x"))
    out = {}
    for name, _, _ in PATHS:
        runs = {k: r for (s, k, p), r in results.items() if s == scene and p == name and k >= 2}
        if 2 not in runs:
            continue
        two = runs[2]
        work_sample = 2.0 * 0.5 * (two["sampling_min"] + two["sampling_max"])
        work_composite = 2.0 * two["compositing"]
        largest = max(runs)
        big = runs[largest]
        imbalance = big["samples_max"] / (big["samples"] / largest) if big.get("samples") else 1.0
        ks = sorted(runs)
        mean_k = sum(ks) / len(ks)
        mean_b = sum(runs[k]["bytes"] for k in ks) / len(ks)
        slope = sum((k - mean_k) * (runs[k]["bytes"] - mean_b) for k in ks) / max(
            1e-9, sum((k - mean_k) ** 2 for k in ks))
        rest = max(0.0, two["frame"] - (two["sampling_max"] + two["exchange"] + two["compositing"]
                                       + two["gather"]))
        rows = []
        for k in (8, 16, 32, 64, 128, 160):
            total_bytes = max(0.0, mean_b + slope * (k - mean_k))
            exchange = alpha * k + total_bytes / k / beta
            gather = alpha * k + width * height * 24 / beta
            sampling = work_sample / k * imbalance
            compositing = work_composite / k
            rows.append({"k": k, "frame": sampling + compositing + exchange + gather + rest,
                         "sampling": sampling, "compositing": compositing,
                         "exchange": exchange, "gather": gather, "bytes": total_bytes})
        out[name] = {"work_sample": work_sample, "work_composite": work_composite, "rest": rest,
                     "imbalance": imbalance, "imbalance_at": largest, "rows": rows}
    return out


def plot(o, results, scenes, counts):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("matplotlib missing: no plot")
        return
    fig, axes = plt.subplots(1, len(scenes), figsize=(6 * len(scenes), 4.5), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        for name, _, _ in PATHS:
            ks = [k for k in counts if (scene, k, name) in results]
            ax.plot(ks, [results[(scene, k, name)]["frame"] for k in ks], "o-", label=f"{name}: frame")
            ax.plot(ks, [results[(scene, k, name)].get("sampling_max", float("nan")) for k in ks], "x--",
                    label=f"{name}: sampling, slowest process")
        ax.set_xlabel("processes (2 cores: above 2 they share)")
        ax.set_ylabel("seconds")
        ax.set_title(scene)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, os.path.join(o.out, "distributed.png"), dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="docs/distributed")
    ap.add_argument("--scenes", default="engine,richtmyer_meshkov")
    ap.add_argument("--np", default="1,2,3,4,6,8")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--size", default="512x512")
    o = ap.parse_args()
    o.root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    o.build = os.path.abspath(o.build)
    o.tmp = os.path.join(o.build, "distributed-runs")
    os.makedirs(o.tmp, exist_ok=True)
    os.makedirs(o.out, exist_ok=True)
    scenes = o.scenes.split(",")
    counts = [int(k) for k in o.np.split(",")]
    raw = {}
    started = datetime.datetime.now(datetime.timezone.utc)
    for rnd in range(o.rounds):
        for scene in scenes:
            for k in counts:
                for name, path, package in (PATHS if k > 1 else PATHS[:1]):
                    r = run(o, scene, k, path, package)
                    raw.setdefault((scene, k, name if k > 1 else "samples"), []).append(r)
                    log(f"round {rnd + 1}/{o.rounds} {scene} np{k} {name}: {r['frame']:.3f} s")
                # The table build against K (64 slices: long enough to time).
                r = run(o, scene, k, "packages", "samples", ["--depth-slices", "64", "--repeat", "1"])
                raw.setdefault((scene, k, "table"), []).append(r)
    results = {}
    for key, runs in raw.items():
        merged = dict(runs[-1])
        for field in ("frame", "sampling_min", "sampling_max", "exchange", "compositing", "gather",
                      "cpu_all", "cpu_max", "table", "rss_max", "rss_root"):
            values = [r[field] for r in runs if isinstance(r.get(field), float)]
            if values:
                merged[field], merged[field + "_lo"], merged[field + "_hi"] = median_range(values)
        results[key] = merged

    lines = ["# Distributed rendering against the process count", "",
             f"Measured {started:%Y-%m-%d %H:%M} UTC on {platform.node()} "
             f"({os.cpu_count()} cores), image {o.size}, {o.rounds} interleaved rounds of "
             f"{o.repeat} frames per run (a run's time is its median frame; the table gives the "
             "median over rounds and the range).", "",
             "Reproduce: `/usr/bin/python3 Testing/Bench/bench_distributed.py --build build "
             f"--out {o.out} --scenes {o.scenes} --np {o.np} --rounds {o.rounds} "
             f"--repeat {o.repeat} --size {o.size}` (under `xvfb-run -a -s \"-screen 0 "
             "1280x1024x24 -noreset\"`).", "",
             "This machine has 2 cores: from 3 processes on they share them, so the wall time "
             "cannot fall; what carries over to a cluster is the work per process (CPU seconds, "
             "samples per process) and the bytes. K = 1 is the single-process mapper.", ""]
    for scene in scenes:
        lines += [f"## {scene}", "",
                  "| K | path | frame (s) [range] | vs K=1 | sampling min-max (s) | exchange (s) | "
                  "compositing (s) | gather (s) | samples per process min-max (M) | balance "
                  "(max/mean) | MB exchanged | MB gathered | peak RSS largest process (MB) | "
                  "CPU s of the run, all processes | table build q=64 (s) |",
                  "|---:|---|---|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
        base = results.get((scene, 1, "samples"), {}).get("frame")
        for k in counts:
            for name, _, _ in (PATHS if k > 1 else PATHS[:1]):
                r = results.get((scene, k, name))
                if not r:
                    continue
                t = results.get((scene, k, "table"), {})
                if k == 1:
                    lines.append(f"| 1 | one process | {r['frame']:.3f} [{r['frame_lo']:.3f}-"
                                 f"{r['frame_hi']:.3f}] | 1 | | | | | {r.get('samples', 0) / 1e6:.1f} | | | | "
                                 f"{r.get('rss_root', 0):.0f} | | {t.get('table', float('nan')):.3f} |")
                    continue
                balance = r["samples_max"] / (r["samples"] / k) if r.get("samples") else float("nan")
                lines.append(
                    f"| {k} | {name} | {r['frame']:.3f} [{r['frame_lo']:.3f}-{r['frame_hi']:.3f}] | "
                    f"{(r['frame'] / base if base else float('nan')):.2f} | "
                    f"{r['sampling_min']:.3f}-{r['sampling_max']:.3f} | {r['exchange']:.3f} | "
                    f"{r['compositing']:.3f} | {r['gather']:.3f} | "
                    f"{r['samples_min'] / 1e6:.2f}-{r['samples_max'] / 1e6:.2f} | {balance:.2f} | "
                    f"{r['bytes'] / 1e6:.1f} | {r['gather_bytes'] / 1e6:.2f} | {r['rss_max']:.0f} | "
                    f"{r['cpu_all']:.2f} | {t.get('table', float('nan')):.3f} |")
        lines.append("")
        m = model(results, scene, o.size)
        if m:
            assumptions = model.__doc__.split("(stated in the report):")[1]
            bullets = [" ".join(b.split()) for b in assumptions.split("\n    - ") if b.strip()]
            lines += [f"### {scene}: modelled wall time on a cluster", "",
                      "From the work measured here, assuming:", ""] + [f"- {b}" for b in bullets] + [
                      "", "| path | K | frame (s) | sampling | compositing | exchange | gather | MB exchanged |",
                      "|---|---:|---:|---:|---:|---:|---:|---:|"]
            for name, v in m.items():
                for row in v["rows"]:
                    lines.append(f"| {name} | {row['k']} | {row['frame']:.4f} | {row['sampling']:.4f} | "
                                 f"{row['compositing']:.4f} | {row['exchange']:.4f} | {row['gather']:.4f} | "
                                 f"{row['bytes'] / 1e6:.1f} |")
            lines.append("")
            for name, v in m.items():
                lines.append(f"- {name}: sampling work {v['work_sample']:.3f} CPU s, compositing "
                             f"{v['work_composite']:.3f} CPU s, the rest {v['rest']:.3f} s per frame, imbalance "
                             f"{v['imbalance']:.2f} (measured at K = {v['imbalance_at']}).")
            lines.append("")
    lines += ["![frame time and the slowest process's sampling time against the process count](distributed.png)", ""]
    write_text(os.path.join(o.out, "README.md"), "\n".join(lines))
    write_json(os.path.join(o.out, "distributed.json"), {f"{s}|{k}|{p}": r for (s, k, p), r in results.items()},
               indent=1)
    plot(o, results, scenes, counts)
    log(f"wrote {os.path.join(o.out, 'README.md')}")


if __name__ == "__main__":
    main()
