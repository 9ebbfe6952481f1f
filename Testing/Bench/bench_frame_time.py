#!/usr/bin/python3
"""Frame time and accuracy of the mappers on one scene, measured, not asserted.

Runs apvRenderVolume for
  - vtkFixedPointVolumeRayCastMapper at a uniform step,
  - our mapper with uniform sampling at the same step,
  - our mapper with adaptive sampling (default tolerances, and a sweep),
all at the same image size and thread count, and a fine uniform reference
(step 1/8 voxel) of our mapper. Runs every configuration --rounds times,
interleaved, and reports the median over the rounds of each run's median
whole-frame time (of --repeat frames), the spread of the rounds, and the RGB
RMSE of each image against the reference; writes them as JSON and Markdown,
and plots accuracy against time.

  Testing/Bench/bench_frame_time.py --build build --scene cranium \
      --file build/Data/cranium-int16-256x256x108.raw --out build/bench
"""
import argparse
import json
import os
import re
import subprocess
import sys

from atomic_write import save_figure, write_json, write_text


def run(renderer, scene, file, out, size, threads, repeat, args):
    cmd = [renderer, "--scene", scene, "--size", size, "--threads", str(threads),
           "--repeat", str(repeat), "--output", out] + args
    if file:
        cmd += ["--file", file]
    if not os.environ.get("DISPLAY"):
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 -noreset"] + cmd
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    values = dict(re.findall(r"^([a-z-]+): (\S+)", text, re.M))
    return {"command": " ".join(cmd), "seconds": float(values["render-seconds-median"]),
            "samples": int(values.get("samples", 0)), "png": out + ".png"}


def rmse(a, b):
    import matplotlib.image as mpimg
    import numpy as np
    x = mpimg.imread(a)[..., :3].astype(np.float64)
    y = mpimg.imread(b)[..., :3].astype(np.float64)
    return float(np.sqrt(np.mean((x - y) ** 2)))


def plot(results, scene, threads, path):
    """Accuracy against frame time; points numbered, names in the legend
    (labels next to the points overlap where configurations are close)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(8.5, 4.5))
    for i, r in enumerate(results, 1):
        marker = "s" if r["name"].startswith("fixed") else ("o" if "uniform" in r["name"] else "^")
        ax.scatter(r["seconds"], r["rmse"], marker=marker, label=f"{i}: {r['name']}")
        if "lowest" in r:
            ax.plot([r["lowest"], r["highest"]], [r["rmse"], r["rmse"]], color="0.6", linewidth=1, zorder=0)
        ax.annotate(str(i), (r["seconds"], r["rmse"]), fontsize=8, xytext=(4, 3),
                    textcoords="offset points")
    ax.set_xlabel("frame time (s; bars: lowest to highest round)")
    ax.set_ylabel("RMSE against fine reference")
    ax.set_yscale("log")
    ax.set_title(f"{scene}: accuracy against time ({threads} threads)")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build")
    p.add_argument("--scene", default="cranium")
    p.add_argument("--file", default="")
    p.add_argument("--out", default="build/bench")
    p.add_argument("--size", default="800x800")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--repeat", type=int, default=5, help="frames per run")
    p.add_argument("--rounds", type=int, default=3, help="interleaved runs of every configuration")
    p.add_argument("--voxel", type=float, default=0.9570312, help="smallest voxel spacing")
    p.add_argument("--quick", action="store_true", help="fewer configurations (for ctest)")
    p.add_argument("--replot", action="store_true",
                   help="only redraw the plot from the frame-time.json in --out")
    o = p.parse_args()
    if o.replot:
        with open(os.path.join(o.out, "frame-time.json")) as f:
            saved = json.load(f)
        plot(saved["results"], saved["scene"], saved["threads"], os.path.join(o.out, "frame-time.png"))
        return
    os.makedirs(o.out, exist_ok=True)
    renderer = os.path.join(o.build, "bin", "apvRenderVolume")
    step = 0.5 * o.voxel

    def go(name, args, repeat=o.repeat):
        r = run(renderer, o.scene, o.file, os.path.join(o.out, name), o.size, o.threads, repeat, args)
        r["name"] = name
        return r

    reference = go("reference-uniform-0.125", ["--sampling", "uniform", "--sample-distance", str(0.125 * o.voxel)], 1)
    configs = [
        ("fixedpoint-0.5", ["--mapper", "fixedpoint", "--sample-distance", str(step)]),
        ("apv-uniform-0.5", ["--sampling", "uniform", "--sample-distance", str(step)]),
        ("apv-adaptive-default", ["--sampling", "adaptive"]),
    ]
    if not o.quick:
        for s in (0.25, 1.0, 2.0):
            configs.append((f"apv-uniform-{s}", ["--sampling", "uniform", "--sample-distance", str(s * o.voxel)]))
        for r in (1 / 256, 1 / 16, 1 / 4):
            # ToleranceRange is the paper merging's tolerance (the default
            # merging is error-bounded and ignores it).
            configs.append((f"apv-adaptive-paper-range-{r:.4f}", ["--sampling", "adaptive", "--merging", "paper",
                                                                 "--tolerance-range", str(r)]))
        for e in (1e-2, 1e-3):
            configs.append((f"apv-adaptive-error-{e:g}", ["--sampling", "adaptive", "--tolerance-error", str(e)]))
        configs.append(("apv-adaptive-quantized-lookup", ["--sampling", "adaptive", "--fractional-lookup", "0"]))
        configs.append(("apv-adaptive-paper-merging", ["--sampling", "adaptive", "--merging", "paper",
                                                       "--merge-transparent", "0"]))
        configs.append(("apv-adaptive-paper-table", ["--sampling", "adaptive", "--quantization", "paper",
                                                    "--preintegration", "paper"]))
        configs.append(("apv-uniform-0.5-post-classification", ["--sampling", "uniform", "--sample-distance", str(step),
                                                               "--compositing", "post-classification"]))
    # Rounds: every configuration once per round, in the same order, so that
    # a slow spell of this shared machine hits all of them alike instead of
    # whichever happened to run then. Each run reports the median of its
    # --repeat frames; the table gives the median over the rounds and the
    # spread (lowest to highest run).
    runs = {name: [] for name, _ in configs}
    for k in range(o.rounds):
        for name, args in configs:
            r = go(name, args)
            runs[name].append(r)
            print(f"round {k + 1}/{o.rounds} {name}: {r['seconds']:.3f} s", flush=True)
    results = []
    for name, _ in configs:
        seconds = sorted(r["seconds"] for r in runs[name])
        r = dict(runs[name][-1])
        r["runs"] = [x["seconds"] for x in runs[name]]
        r["seconds"] = seconds[len(seconds) // 2]
        r["lowest"] = seconds[0]
        r["highest"] = seconds[-1]
        results.append(r)
    for r in results:
        r["rmse"] = rmse(r["png"], reference["png"])
    write_json(os.path.join(o.out, "frame-time.json"),
               {"scene": o.scene, "size": o.size, "threads": o.threads, "repeat": o.repeat, "rounds": o.rounds,
                "reference": reference, "results": results}, indent=2)
    lines = [f"Scene {o.scene}, {o.size} pixels, {o.threads} threads; frame time: median over {o.rounds} "
             f"interleaved rounds of the median of {o.repeat} frames, spread from the lowest to the highest "
             f"round; RMSE of RGB in [0, 1] against our uniform render at 1/8 voxel.", "",
             "| configuration | frame time (s) | spread (s) | samples | RMSE |", "| --- | ---: | ---: | ---: | ---: |"]
    for r in results:
        lines.append(f"| {r['name']} | {r['seconds']:.3f} | {r['lowest']:.2f}-{r['highest']:.2f} | "
                     f"{r['samples'] or '-'} | {r['rmse']:.4f} |")
    table = "\n".join(lines)
    write_text(os.path.join(o.out, "frame-time.md"), table + "\n")
    print(table)
    plot(results, o.scene, o.threads, os.path.join(o.out, "frame-time.png"))


if __name__ == "__main__":
    main()
