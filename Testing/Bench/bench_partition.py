#!/usr/bin/env python3
"""The entropy partitioner's measured quality (issue 9).

    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" /usr/bin/python3 \\
        Testing/Bench/bench_partition.py --build build --out docs/partition \\
        [--scenes richtmyer_meshkov,tacc_turbulence,miranda,engine,cranium,uneven] \\
        [--np 2,4,8] [--rounds 2] [--repeat 2] [--size 384x384]

For each scene (Testing/Scenes/NAME.json; "uneven" is an analytic field
made here, see UNEVEN below):

1. Per-patch costs. One process (2 threads) renders the volume cut into
   patches (32^3 and 16^3 cells) and reports each patch's entropy, its
   calibrated estimate (adaptive samples along a few rays) and the CPU
   seconds its sampling took (apvRenderVolume --patch-report, the median of
   the timed frames). From these: the correlation between each estimate and
   the measured cost, the paper's premise.
2. Measured runs. mpiexec -np K (1 thread per process, fragment packages),
   each process reading its z slab, with each assignment: the z slabs as they are ("slabs", no
   partitioner), contiguous, round robin, the paper's on entropy, LPT on
   entropy, LPT on the calibrated estimate. Runs are interleaved: round 1
   runs every (scene, K, method), then round 2. Recorded per process: the
   estimated load, the sampling CPU seconds and the samples. The figure of
   merit is the largest sampling CPU seconds of a process: what the sampling
   phase takes with a core per process. This 2-core VM time-shares its cores
   above 2 processes, so wall times there measure the VM, not the balance;
   at K = 2 the frame time is reported too.
3. Simulated runs, K = 2 to 160: the per-patch costs of step 1 (16^3
   patches) assigned by the core's own apv::AssignPatches
   (apvSimulateAssignment); the makespan is the largest per-process sum of
   measured costs.

Writes OUT/README.md, OUT/partition.json and OUT/patches-SCENE.csv.
"""

import argparse
import csv
import datetime
import json
import math
import os
import platform
import statistics
import subprocess
import sys

from atomic_write import atomic_open, write_json, write_text

CONFIGS = [
    # name, --partition, --partition-cost
    ("slabs", "none", "entropy"),
    ("contiguous", "contiguous", "entropy"),
    ("round-robin", "round-robin", "entropy"),
    ("paper (entropy)", "paper", "entropy"),
    ("lpt (entropy)", "lpt", "entropy"),
    ("lpt (samples)", "lpt", "samples"),
]

# The analytic field with uneven features: 192^3 points, a smooth dim
# background (transparent), and three busy regions of different sizes and
# frequencies in different corners, so that z slabs and contiguous runs of
# patches get very different work.
UNEVEN_N = 192


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def make_uneven(folder):
    import numpy as np
    n = UNEVEN_N
    raw = os.path.join(folder, f"uneven_{n}x{n}x{n}_float32.raw")
    if not os.path.exists(raw):
        x, y, z = np.meshgrid(*(np.linspace(0.0, 1.0, n, dtype=np.float32),) * 3, indexing="ij")
        v = 0.1 + 0.1 * x  # smooth background, below the opacity ramp
        # A ball of fine ripples near (0.25, 0.25, 0.75).
        r = np.sqrt((x - 0.25) ** 2 + (y - 0.25) ** 2 + (z - 0.75) ** 2)
        ball = r < 0.2
        v = np.where(ball, 0.6 + 0.35 * np.sin(60.0 * r) * np.cos(40.0 * x), v)
        # A turbulent slab in the upper corner.
        blob = (x > 0.7) & (y > 0.6) & (z > 0.65)
        v = np.where(blob, 0.55 + 0.3 * np.sin(23.0 * x + 17.0 * y) * np.sin(29.0 * z), v)
        # A thin smooth shell around the centre.
        s = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.4) ** 2)
        v = np.where(np.abs(s - 0.3) < 0.015, 0.5, v)
        # x fastest on disk, as the scene format says.
        # Atomic: the file is kept for later runs because it exists, so a partial one would stay.
        with atomic_open(raw, "wb") as f:
            v.astype(np.float32).transpose(2, 1, 0).tofile(f)
    c = (n - 1) / 2.0
    scene = {
        "description": "An analytic field with uneven features (bench_partition.py): rippled ball, turbulent corner, thin shell, transparent background.",
        "volume": {"file": os.path.basename(raw), "format": "raw", "dims": [n, n, n], "type": "float32"},
        "image_size": [512, 512],
        "camera": {"position": [c + 2.2 * n, c - 1.6 * n, c + 1.4 * n], "focal_point": [c, c, c],
                   "view_up": [0, 0, 1], "view_angle": 30, "parallel_projection": False,
                   "parallel_scale": 1.0, "clipping_range": [0.5 * n, 6.0 * n]},
        "transfer_function": {
            "scalar_opacity_unit_distance": 2.0,
            "opacity_points": [[0.0, 0.0], [0.28, 0.0], [0.5, 0.08], [1.0, 0.5]],
            "color_points": [[0.0, 0.1, 0.2, 0.9], [0.5, 0.95, 0.9, 0.8], [1.0, 0.9, 0.3, 0.1]],
        },
        "background": [0.0, 0.0, 0.0],
    }
    path = os.path.join(folder, "uneven.json")
    with open(path, "w") as f:
        json.dump(scene, f, indent=1)
    return path


def scene_file(o, scene):
    if scene == "uneven":
        return make_uneven(o.tmp)
    return os.path.join(o.root, "Testing", "Scenes", scene + ".json")


def run(o, scene, k, partition, cost, threads, extra=()):
    out = os.path.join(o.tmp, f"{scene}-np{k}-{partition}-{cost}")
    # Fragments: the packages path's cheap mode (issue 8: the same image for
    # 150x fewer bytes than samples), so that the frame times show the
    # balance, not the exchange; slabs take the images path by themselves.
    cmd = [os.path.join(o.build, "bin", "apvRenderVolume"), "--scene-file", scene_file(o, scene),
           "--size", o.size, "--repeat", str(o.repeat), "--output", out, "--threads", str(threads),
           "--package", "fragments"]
    if partition != "none":
        cmd += ["--partition", partition, "--partition-cost", cost]
    cmd += list(extra)
    if k > 1:
        cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-np", str(k)] + cmd
    p = subprocess.run(["timeout", "--kill-after=10", "900"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-3000:]}")
    values = {}
    for line in p.stdout.splitlines():
        if ": " in line:
            key, value = line.split(": ", 1)
            values[key.strip()] = value.strip()
    values["command"] = " ".join(cmd)
    return values


def floats(text):
    return [float(x) for x in text.split()] if text else []


def imbalance(loads):
    mean = sum(loads) / len(loads) if loads else 0.0
    return max(loads) / mean if mean > 0 else 1.0


def correlations(rows):
    import numpy as np
    e = np.array([float(r["entropy"]) for r in rows])
    s = np.array([float(r["samples_estimate"]) for r in rows])
    t = np.array([float(r["sampling_cpu_seconds"]) for r in rows])
    busy = e > 0.0

    def corr(a, b):
        return float(np.corrcoef(a, b)[0, 1]) if len(a) > 2 and a.std() > 0 and b.std() > 0 else float("nan")

    return {
        "patches": len(rows),
        "non_constant": int(busy.sum()),
        "entropy_all": corr(e, t),
        "samples_all": corr(s, t),
        "entropy_non_constant": corr(e[busy], t[busy]),
        "samples_non_constant": corr(s[busy], t[busy]),
        "seconds_total": float(t.sum()),
        "seconds_in_constant_patches": float(t[~busy].sum()),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="docs/partition")
    ap.add_argument("--scenes", default="richtmyer_meshkov,tacc_turbulence,miranda,engine,cranium,uneven")
    ap.add_argument("--np", default="2,4,8")
    ap.add_argument("--simulate", default="2,4,8,16,32,64,128,160")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--size", default="384x384")
    ap.add_argument("--report-only", action="store_true",
                    help="write README.md again from OUT/partition.json, without running")
    o = ap.parse_args()
    o.root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    o.build = os.path.abspath(o.build)
    o.out = os.path.abspath(o.out)
    o.tmp = os.path.join(o.build, "bench", "partition")
    os.makedirs(o.tmp, exist_ok=True)
    os.makedirs(o.out, exist_ok=True)
    scenes = o.scenes.split(",")
    ks = [int(k) for k in o.np.split(",")]
    if o.report_only:
        with open(os.path.join(o.out, "partition.json")) as f:
            results = json.load(f)
        o.size, o.repeat, o.rounds = results["size"], results["repeat"], results["rounds"]
        write_report(o, results, scenes, ks)
        print(f"wrote {os.path.join(o.out, 'README.md')}")
        return

    results = {"date": datetime.date.today().isoformat(), "machine": platform.node(),
               "cores": os.cpu_count(), "size": o.size, "repeat": o.repeat, "rounds": o.rounds,
               "command": " ".join(sys.argv), "scenes": {}}
    # 1. Per-patch costs, and 3. the simulation from them.
    for scene in scenes:
        entry = results["scenes"].setdefault(scene, {"patches": {}, "simulated": [], "runs": {}})
        for size in (32, 16):
            report = os.path.join(o.out, f"patches-{scene}-{size}.csv")
            log(f"{scene}: per-patch costs, {size}^3 patches")
            v = run(o, scene, 1, "lpt", "entropy", 2,
                    ["--partition-patch-size", str(size), "--patch-report", report, "--repeat", "3"])
            with open(report) as f:
                rows = list(csv.DictReader(f))
            c = correlations(rows)
            c["measure_seconds"] = float(v["partition-measure-seconds-max"])
            c["command"] = v["command"]
            entry["patches"][str(size)] = c
        sim = subprocess.run([os.path.join(o.build, "Testing", "Bench", "apvSimulateAssignment"),
                              os.path.join(o.out, f"patches-{scene}-16.csv")] + o.simulate.split(","),
                             capture_output=True, text=True, check=True)
        entry["simulated"] = list(csv.DictReader(sim.stdout.splitlines()))
    # 2. Measured runs, interleaved.
    for r in range(o.rounds):
        for scene in scenes:
            for k in ks:
                for name, partition, cost in CONFIGS:
                    log(f"round {r + 1}: {scene}, {k} processes, {name}")
                    v = run(o, scene, k, partition, cost, 1)
                    runs = results["scenes"][scene]["runs"].setdefault(f"{k}:{name}", [])
                    # Partitioned runs report medians over the timed frames;
                    # the slabs, the last frame's figures.
                    cpu = floats(v.get("sampling-cpu-seconds-per-process",
                                       v.get("sampling-cpu-seconds-per-process-last", "")))
                    samples = floats(v.get("samples-per-process",
                                           v.get("samples-per-process-last", "")))
                    frames = floats(v.get("render-seconds-all", ""))
                    runs.append({
                        "frame": float(v["render-seconds-median"].split()[0]),
                        # After the first (which builds the table and every
                        # block's patch statistics).
                        "frame_steady": med(frames[1:]) if len(frames) > 1 else float("nan"),
                        "estimated": floats(v.get("estimated-load-per-process", "")),
                        "cpu": cpu, "samples": samples,
                        "cpu_max": max(cpu),
                        "cpu_imbalance": imbalance(cpu),
                        "samples_imbalance": imbalance(samples),
                        "command": v["command"],
                    })
                    # Saved as it grows, so that a failed run leaves the
                    # measurements before it.
                    write_json(os.path.join(o.out, "partition.json"), results, indent=1)
    write_json(os.path.join(o.out, "partition.json"), results, indent=1)
    write_report(o, results, scenes, ks)
    print(f"wrote {os.path.join(o.out, 'README.md')}")


def med(values):
    return statistics.median(values) if values else float("nan")


def spread(values):
    return f"{min(values):.3g}-{max(values):.3g}" if len(values) > 1 else "-"


def ratios(base, values):
    """Per round: the speed-up of `values` over `base` measured in the same
    round (the VM's speed drifts between rounds; within one, the runs of a
    scene and process count follow each other)."""
    return [b / v for b, v in zip(base, values) if v > 0]


def write_report(o, results, scenes, ks):
    lines = [
        "# The entropy partitioner: measured load balance (issue 9)",
        "",
        f"Measured {results['date']} on this {results['cores']}-core VM; images {o.size}, "
        f"{o.repeat} timed frames per run (median), {o.rounds} interleaved rounds.",
        "What the figures say is in the top-level README (\"Load balancing: the entropy",
        "partitioner\", Measured); the per-patch costs are in patches-SCENE-SIZE.csv.",
        "",
        "Reproduce:",
        "",
        "    xvfb-run -a -s \"-screen 0 1280x1024x24 -noreset\" /usr/bin/python3 \\",
        f"        Testing/Bench/bench_partition.py --build build --out docs/partition \\",
        f"        --scenes {','.join(scenes)} --np {','.join(map(str, ks))} --simulate {o.simulate} \\",
        f"        --rounds {o.rounds} --repeat {o.repeat} --size {o.size}",
        "",
        "## 1. Does entropy predict the sampling cost? (the paper's premise)",
        "",
        "Pearson correlation, over the patches of one single-process render, between each",
        "estimate and the CPU seconds spent sampling the patch (median of 3 frames). The",
        "transfer function decides what is sampled; neither estimate knows it.",
        "",
        "| scene | patch | patches (non-constant) | entropy, all | samples est., all | entropy, non-constant | samples est., non-constant | time in constant patches |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for scene in scenes:
        for size, c in sorted(results["scenes"][scene]["patches"].items(), key=lambda x: -int(x[0])):
            lines.append(
                f"| {scene} | {size}^3 | {c['patches']} ({c['non_constant']}) | {c['entropy_all']:+.2f} | "
                f"{c['samples_all']:+.2f} | {c['entropy_non_constant']:+.2f} | {c['samples_non_constant']:+.2f} | "
                f"{100.0 * c['seconds_in_constant_patches'] / max(c['seconds_total'], 1e-30):.1f}% |")
    lines += [
        "",
        "## 2. Measured runs",
        "",
        "The largest sampling CPU seconds of a process (median over rounds, range), its ratio",
        "to the mean (imbalance), the same ratio for samples, the estimated imbalance (what",
        "the assignment believed), and the speed-up of the sampling phase over the",
        "contiguous baseline (largest CPU seconds of contiguous over this one's, in the same",
        "round; median and range over rounds: the VM's speed drifts between rounds by up to",
        "a third, more than between neighbouring runs). Each process",
        "samples with one thread; above 2 processes they share this VM's 2 cores, which",
        "CPU seconds do not see. Frame: the median of the timed frames after the first when",
        "the run has them (\"steady\"); otherwise the median of all, which with 2 frames is",
        "the slower, the first, whose setup (the table, every block's patch statistics) grows",
        "with the number of blocks. Wall times above 2 processes measure the time-sharing.",
        "",
    ]
    for scene in scenes:
        runs = results["scenes"][scene]["runs"]
        lines += [f"### {scene}", "",
                  "| K | assignment | sampling CPU s, max (range) | imbalance, CPU | imbalance, samples | imbalance, estimated | speed-up over contiguous (range) | frame (s) | steady frame (s) |",
                  "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for k in ks:
            base = [r["cpu_max"] for r in runs.get(f"{k}:contiguous", [])]
            for name, _, _ in CONFIGS:
                rs = runs.get(f"{k}:{name}", [])
                if not rs:
                    continue
                cpu = [r["cpu_max"] for r in rs]
                est = imbalance(rs[0]["estimated"]) if rs[0]["estimated"] else float("nan")
                frame = med([r["frame"] for r in rs])
                steady = med([r.get("frame_steady", float("nan")) for r in rs])
                lines.append(
                    f"| {k} | {name} | {med(cpu):.3f} ({spread(cpu)}) | {med([r['cpu_imbalance'] for r in rs]):.2f} | "
                    f"{med([r['samples_imbalance'] for r in rs]):.2f} | {est:.2f} | "
                    f"{med(ratios(base, cpu)):.2f}x ({spread(ratios(base, cpu))}) | "
                    f"{frame:.2f} | {'-' if math.isnan(steady) else f'{steady:.2f}'} |")
        lines.append("")
    lines += [
        "## 3. Simulated, K = 2 to 160",
        "",
        "The 16^3 patches' measured CPU seconds (section 1), assigned by the core's",
        "apv::AssignPatches (`apvSimulateAssignment patches-SCENE-16.csv K ...`); the",
        "makespan is the largest per-process sum. \"lpt (measured)\" assigns on the measured",
        "costs themselves: the bound no estimate can beat. Speed-up over contiguous:",
        "",
    ]
    sims = {s: results["scenes"][s]["simulated"] for s in scenes}
    configs = [(r["method"], r["estimate"]) for r in sims[scenes[0]] if r["processes"] == sims[scenes[0]][0]["processes"]]
    for scene in scenes:
        kk = sorted({int(r["processes"]) for r in sims[scene]})
        lines += [f"### {scene}", "",
                  "| assignment | " + " | ".join(f"K={k}" for k in kk) + " |",
                  "| --- | " + " | ".join("---:" for _ in kk) + " |"]
        for method, estimate in configs:
            cells = []
            for k in kk:
                row = next(r for r in sims[scene] if int(r["processes"]) == k and r["method"] == method and r["estimate"] == estimate)
                cells.append(f"{float(row['speedup_over_contiguous']):.2f}x ({float(row['imbalance']):.2f})")
            lines.append(f"| {method} ({estimate}) | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["(In parentheses: the largest load over the mean.)", ""]
    write_text(os.path.join(o.out, "README.md"), "\n".join(lines))


if __name__ == "__main__":
    main()
