#!/usr/bin/python3
"""Accuracy-time study: every renderer against a converged reference.

    /usr/bin/python3 Testing/Bench/study.py --build build --out docs/study \\
        [--scenes a,b,...] [--rounds 3] [--repeat 3] [--threads 2] [--quick] \\
        [--configs FILE] [--only NAMES|FAMILIES] [--scaling] [--size WxH]

For each scene file in Testing/Scenes (or those named):
  - the converged reference (apvReference, cached under BUILD/study-reference,
    keyed by the scene file, its volume file's size and mtime, apvReference's
    mtime, the step and the image size);
  - every configuration of CONFIGURATIONS below (ours, fixed point, GPU),
    run --rounds times INTERLEAVED (round 1 runs all of them, then round 2,
    ...), each run with --repeat frames; a run's time is its median frame;
  - scored with apvCompareImages: our float EXR for our mapper, the 8-bit
    PNG for VTK's mappers, and our PNG too (8-bit against 8-bit);
  - OUT/SCENE.{csv,md,png,json} and the summary OUT/README.md.
--scaling writes OUT/scaling.{md,png} instead: frame time against image size,
volume size and threads, and the fit of frame time on the sample count.
--quick is the CI smoke run (Bench.StudySmoke): marschner_lobb at 128x128, a
handful of configurations, 1 round, 1 frame, a coarse reference (1/4 voxel,
no convergence requirement); it checks its outputs and exits non-zero if
they are missing or not sensible.
"""
import argparse
import csv
import datetime
import hashlib
import json
import math
import os
import platform
import re
import shlex
import subprocess
import sys
from fractions import Fraction

from atomic_write import atomic_open, save_figure, write_text

# ---------------------------------------------------------------------------
# The configurations: edit here. The renderer's options change while it is
# being sped up, so everything the study runs is in this one place.
#
# (name, family, apvRenderVolume arguments). An argument "Xvoxel" is X times
# the scene's smallest voxel spacing (world units). --configs FILE (JSON)
# adds configurations or arguments, see load_configs().
# ---------------------------------------------------------------------------
UNIFORM_STEPS = ["2", "1", "1/2", "1/4", "1/8"]  # voxels: ours, uniform and post-classification
# Adaptive sampling, error-bounded merging (the default): ToleranceError per
# voxel; None: the mapper's default (1e-4).
TOLERANCE_ERRORS = ["3e-2", "1e-2", "3e-3", "1e-3", "3e-4", None, "3e-5"]
# Adaptive sampling, the paper's merging: ToleranceRange (1/64 was the
# default until the error bound replaced it).
TOLERANCE_RANGES = ["1/16", "1/64", "1/256"]
VTK_STEPS = ["2", "1", "1/2", "1/4"]  # voxels: fixed point and GPU
# q, at the adaptive default: uniform steps of one length read a slice
# pre-blended at that length, so only adaptive sampling uses the depth axis.
DEPTH_SLICES = [8, 16, 32, 64, 128]
TABLE_SIZES = [128, 256, 512]  # n, at uniform 1/2 voxel
PAPER_TABLE = ["--preintegration", "paper", "--quantization", "paper"]


def voxels(fraction):
    return f"{fraction}voxel"


def uniform(step):
    return ["--sampling", "uniform", "--sample-distance", voxels(step)]


def decimal(fraction):
    """ "1/64" -> "0.015625" (the renderer reads decimal numbers only)."""
    return f"{float(Fraction(fraction)):.17g}"


def adaptive(tolerance_error=None):
    return ["--sampling", "adaptive"] + (
        [] if tolerance_error is None else ["--merging", "error", "--tolerance-error", tolerance_error])


def adaptive_paper(tolerance_range):
    return ["--sampling", "adaptive", "--merging", "paper", "--tolerance-range", decimal(tolerance_range)]


CONFIGURATIONS = (
    [(f"uniform-{d}", "uniform", uniform(d)) for d in UNIFORM_STEPS]
    + [("adaptive-default" if e is None else f"adaptive-error-{e}", "adaptive", adaptive(e)) for e in TOLERANCE_ERRORS]
    + [(f"adaptive-paper-range-{r}", "adaptive-paper", adaptive_paper(r)) for r in TOLERANCE_RANGES]
    + [("adaptive-default-paper-table", "paper-table", adaptive() + PAPER_TABLE),
       ("uniform-1/2-paper-table", "paper-table", uniform("1/2") + PAPER_TABLE)]
    + [(f"adaptive-default-q{q}", "table-depth-slices", adaptive() + ["--depth-slices", str(q)]) for q in DEPTH_SLICES]
    + [(f"uniform-1/2-n{n}", "table-size", uniform("1/2") + ["--table-size", str(n)]) for n in TABLE_SIZES]
    + [(f"post-classification-{d}", "post-classification", uniform(d) + ["--compositing", "post-classification"])
       for d in UNIFORM_STEPS]
    + [(f"fixedpoint-{d}", "fixedpoint", ["--mapper", "fixedpoint", "--sample-distance", voxels(d)]) for d in VTK_STEPS]
    + [(f"gpu-{d}", "gpu", ["--mapper", "gpu", "--sample-distance", voxels(d)]) for d in VTK_STEPS]
)

# The CI smoke run's configurations (names from the list above).
QUICK_CONFIGURATIONS = ["uniform-2", "uniform-1/2", "uniform-1/4", "adaptive-default",
                        "post-classification-1/2", "fixedpoint-1", "gpu-1"]

# Family: (legend, colour, marker, whether its points form a sweep joined by a line).
FAMILIES = {
    "uniform": ("ours, uniform", "tab:blue", "o", True),
    "adaptive": ("ours, adaptive, error-bounded (tolerance-error sweep)", "tab:orange", "^", True),
    "adaptive-paper": ("ours, adaptive, paper merging (tolerance-range sweep)", "tab:olive", "<", True),
    "today": ("landed main before this study (same scene, same run)", "tab:pink", "h", False),
    "post-classification": ("ours, post-classification", "tab:green", "v", True),
    "paper-table": ("ours, paper table (Eq. 5-7)", "tab:red", "X", False),
    "table-depth-slices": ("ours, table q sweep (adaptive default)", "tab:purple", "P", True),
    "table-size": ("ours, table n sweep (uniform 1/2)", "tab:brown", "D", True),
    "fixedpoint": ("vtkFixedPointVolumeRayCastMapper (8-bit)", "black", "s", True),
    "gpu": ("vtkGPUVolumeRayCastMapper, llvmpipe (8-bit)", "tab:gray", "*", True),
}
OUR_FAMILIES = [f for f in FAMILIES if f not in ("fixedpoint", "gpu", "today")]

# --today-build DIR: these configurations also run with DIR's renderer (the
# code before this work), in the same interleaved rounds, so that "a third
# of today's time" is a ratio measured side by side (--today-label names
# that code in the reports).
TODAY_CONFIGURATIONS = [("today-uniform-1/2", "today", uniform("1/2")),
                        ("today-uniform-1/4", "today", uniform("1/4")),
                        ("today-adaptive-default", "today", ["--sampling", "adaptive"]),
                        ("today-adaptive-error-1e-2", "today", adaptive("1e-2"))]

# The headline's families: (label, families pooled into one Pareto front).
HEADLINE_FAMILIES = [("uniform", ["uniform"]), ("adaptive", ["adaptive"]),
                     ("ours (fastest)", OUR_FAMILIES), ("fixed point", ["fixedpoint"]), ("GPU", ["gpu"])]

# The reference: starting step (voxels), RMS target of the change on halving,
# the most images it renders; the smoke run's coarse reference.
REFERENCE_STEP = 1 / 16
REFERENCE_TARGET_RMS = 1e-5
REFERENCE_MAX_LEVELS = 4
QUICK_REFERENCE_STEP = 1 / 4

# Scaling figures (--scaling).
SCALING = {
    "scene": "marschner_lobb",
    "image_sizes": [256, 512, 1024, 2048],
    "volume_dims": [64, 128, 256, 512],
    "threads": [1, 2],
    "configurations": ["adaptive-default", "uniform-1/2", "fixedpoint-1/2"],
}

SHIFT_SEARCH = 2  # pixels, the alignment check
EIGHT_BIT_CAP_DB = 10 * math.log10(12 * 255 ** 2)  # uniform rounding to 1/255: 58.9 dB

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# ---------------------------------------------------------------------------
# Configurations
# ---------------------------------------------------------------------------
def load_configs(path, configs):
    """--configs FILE: either a JSON list of [name, family, [arguments]]
    (added; a name already present is replaced), or an object with
      "configurations": that list,
      "replace": true to drop the built-in list first,
      "extra_args": {"FAMILY" or "*" or "ours": [arguments]} appended to the
                    configurations of that family (all, all of ours),
      "drop": [names] to leave out,
      "scaling": {keys of SCALING} to change the scaling run (sizes, ...)."""
    with open(path) as f:
        spec = json.load(f)
    if isinstance(spec, list):
        spec = {"configurations": spec}
    configs = [] if spec.get("replace") else list(configs)
    for name, family, args in spec.get("configurations", []):
        if family not in FAMILIES:
            raise SystemExit(f"--configs: {name}: unknown family {family} (one of {', '.join(FAMILIES)})")
        configs = [c for c in configs if c[0] != name] + [(name, family, list(args))]
    unknown = set(spec.get("scaling", {})) - set(SCALING)
    if unknown:
        raise SystemExit(f"--configs: unknown scaling keys {', '.join(sorted(unknown))}")
    SCALING.update(spec.get("scaling", {}))
    drop = set(spec.get("drop", []))
    configs = [c for c in configs if c[0] not in drop]
    extra = spec.get("extra_args", {})
    out = []
    for name, family, args in configs:
        add = list(extra.get("*", [])) + list(extra.get(family, []))
        if family in OUR_FAMILIES:
            add += list(extra.get("ours", []))
        out.append((name, family, list(args) + add))
    return out


def resolve_args(args, voxel):
    """ "Xvoxel" -> X times the smallest spacing (X may be a fraction a/b)."""
    out = []
    for a in args:
        m = re.fullmatch(r"([0-9.eE+-]+)(?:/([0-9.eE+-]+))?voxels?", str(a))
        if m:
            value = float(m.group(1)) / (float(m.group(2)) if m.group(2) else 1.0)
            out.append(f"{value * voxel:.17g}")
        else:
            out.append(str(a))
    return out


def mapper_of(args):
    return args[args.index("--mapper") + 1] if "--mapper" in args else "apv"


def safe(name):
    return re.sub(r"[^A-Za-z0-9.-]+", "_", name)


# ---------------------------------------------------------------------------
# Running the tools
# ---------------------------------------------------------------------------
def keys(text):
    """`key: value` lines -> dict of the first token of each value (and the
    whole value under key + '*')."""
    out = {}
    for k, v in re.findall(r"^([A-Za-z0-9-]+): (.*)$", text, re.M):
        out.setdefault(k, v.split()[0] if v.split() else "")
        out.setdefault(k + "*", v)
    return out


def number(d, key, default=float("nan")):
    try:
        return float(d[key])
    except (KeyError, ValueError):
        return default


def run(cmd, timeout=3600):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{shlex.join(cmd)} failed ({p.returncode}):\n{p.stderr.strip()[-2000:]}")
    return p.stdout


class Tools:
    def __init__(self, build, today_build=""):
        self.build = os.path.abspath(build)
        self.render = os.path.join(self.build, "bin", "apvRenderVolume")
        self.today_render = os.path.join(os.path.abspath(today_build), "bin", "apvRenderVolume") \
            if today_build else ""
        if self.today_render and not os.access(self.today_render, os.X_OK):
            raise SystemExit(f"--today-build: {self.today_render} is missing")
        self.reference = os.path.join(self.build, "bin", "apvReference")
        self.compare = os.path.join(self.build, "bin", "apvCompareImages")
        for tool in (self.render, self.reference, self.compare):
            if not os.access(tool, os.X_OK):
                raise SystemExit(f"{tool} is missing: build first (bash scripts/build.sh)")

    def volume_info(self, scene):
        info = keys(run([self.render, "--scene-file", scene, "--print-volume-info"]))
        return {"min_spacing": float(info["min-spacing"]), "volume_bytes": int(info["volume-bytes"]),
                "dims": info["dims*"], "image": info["image"]}

    def compare_images(self, reference, image, shift=None, quantize=None, background=None):
        cmd = [self.compare, "--reference", reference, "--image", image]
        if shift is not None:
            cmd += ["--shift-search", str(shift)]
        if quantize:
            cmd += ["--quantize-image", str(quantize)]
        if background and any(background):
            cmd += ["--background", ",".join(f"{b:.17g}" for b in background)]
        return keys(run(cmd))


# ---------------------------------------------------------------------------
# Scenes and the reference
# ---------------------------------------------------------------------------
def read_scene(path):
    with open(path) as f:
        scene = json.load(f)
    volume = scene.get("volume", {})
    file = volume.get("file")
    if file and not os.path.isabs(file):
        file = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), file))
    return scene, file


def reference_for(tools, scene_path, name, size, threads, quick, cache_dir, log):
    """The reference EXR and its sidecar, computed or taken from the cache."""
    scene, volume_file = read_scene(scene_path)
    step = QUICK_REFERENCE_STEP if quick else REFERENCE_STEP
    key = hashlib.sha256()
    with open(scene_path, "rb") as f:
        key.update(f.read())
    if volume_file and os.path.exists(volume_file):
        st = os.stat(volume_file)
        key.update(f"volume {st.st_size} {st.st_mtime_ns}".encode())
    key.update(f"tool {os.stat(tools.reference).st_mtime_ns}".encode())
    mode = "coarse" if quick else f"target {REFERENCE_TARGET_RMS} levels {REFERENCE_MAX_LEVELS}"
    key.update(f"step {step!r} size {size} {mode}".encode())
    os.makedirs(cache_dir, exist_ok=True)
    prefix = os.path.join(cache_dir, f"{safe(name)}-{size}-{key.hexdigest()[:16]}")
    if os.path.exists(prefix + ".exr") and os.path.exists(prefix + ".json"):
        log(f"{name}: reference from the cache, {prefix}.exr")
        cached = True
    else:
        cmd = [tools.reference, "--scene-file", scene_path, "--output", prefix, "--size", size,
               "--threads", str(threads), "--step-voxels", f"{step:.17g}"]
        if not quick:
            cmd += ["--target-rms", f"{REFERENCE_TARGET_RMS:g}", "--max-levels", str(REFERENCE_MAX_LEVELS)]
        log(f"{name}: computing the reference: {shlex.join(cmd)}")
        text = run(cmd, timeout=6 * 3600)
        write_text(prefix + ".txt", text)
        cached = False
    with open(prefix + ".json") as f:
        info = json.load(f)
    info["cached"] = cached
    info["path"] = prefix + ".exr"
    info["quick"] = quick
    return info


# ---------------------------------------------------------------------------
# Runs and scores
# ---------------------------------------------------------------------------
def run_configurations(tools, scene_path, configs, voxel, size, o, run_dir, log, label=""):
    """Every configuration --rounds times, interleaved; returns one dict per
    configuration with the rounds' times and the last run's key values."""
    os.makedirs(run_dir, exist_ok=True)
    results = {name: {"name": name, "family": family, "args": args, "rounds": [], "error": None}
               for name, family, args in configs}
    for k in range(o.rounds):
        for name, family, args in configs:
            r = results[name]
            if r["error"]:
                continue
            prefix = os.path.join(run_dir, safe(name))
            renderer = tools.today_render if family == "today" else tools.render
            cmd = [renderer, "--scene-file", scene_path, "--output", prefix, "--size", size,
                   "--threads", str(o.threads), "--repeat", str(o.repeat)] + resolve_args(args, voxel)
            try:
                values = keys(run(cmd))
            except (RuntimeError, subprocess.TimeoutExpired) as e:
                r["error"] = str(e).splitlines()[0]
                log(f"{label}round {k + 1}/{o.rounds} {name}: FAILED {e}")
                continue
            r["rounds"].append(number(values, "render-seconds-median"))
            r["command"] = shlex.join(cmd)
            r["values"] = values
            r["prefix"] = prefix
            log(f"{label}round {k + 1}/{o.rounds} {name}: {r['rounds'][-1]:.3f} s")
    out = []
    for name, family, args in configs:
        r = results[name]
        times = sorted(r["rounds"])
        r["mapper"] = mapper_of(args)
        r["seconds"] = times[len(times) // 2] if times else float("nan")
        r["seconds_min"] = times[0] if times else float("nan")
        r["seconds_max"] = times[-1] if times else float("nan")
        v = r.get("values", {})
        r["samples"] = int(number(v, "samples", 0))
        r["cells"] = int(number(v, "cells-visited", 0))
        r["peak_mb"] = number(v, "peak-resident-mb")
        r["table_build_seconds"] = number(v, "table-build-seconds-first-frame")
        r["depth_slices"] = int(number(v, "depth-slices", 0))
        r["table_size"] = int(number(v, "table-size", 0))
        out.append(r)
    return out


def score(tools, results, reference, background, alignment_of_ours):
    """PSNR, RMSE, bias against the reference; the alignment check for every
    VTK mapper run and for `alignment_of_ours`."""
    nan = float("nan")
    for r in results:
        for k in ("psnr", "psnr_float", "psnr_8bit", "psnr_float_8bit", "rmse", "bias", "max_error",
                  "rmse_8bit", "bias_8bit"):
            r[k] = nan
        r["best_shift"] = None
        r["subpixel_shift"] = None
        if r["error"] or "prefix" not in r:
            continue
        png = r["prefix"] + ".png"
        check = r["mapper"] != "apv" or r["name"] == alignment_of_ours
        p = tools.compare_images(reference, png, shift=SHIFT_SEARCH if check else None, background=background)
        r["psnr_8bit"] = number(p, "psnr-db")
        r["rmse_8bit"] = number(p, "rmse")
        r["bias_8bit"] = number(p, "mean-error")
        if check:
            r["best_shift"] = p.get("best-shift*", "")
            r["subpixel_shift"] = p.get("subpixel-shift-estimate*", "")
            r["psnr_at_best_shift"] = number(p, "psnr-at-best-shift-db")
        if r["mapper"] == "apv":
            f = tools.compare_images(reference, r["prefix"] + ".exr",
                                     shift=SHIFT_SEARCH if check else None, background=background)
            q = tools.compare_images(reference, r["prefix"] + ".exr", quantize=8, background=background)
            r["psnr_float"] = number(f, "psnr-db")
            r["psnr_float_8bit"] = number(q, "psnr-db")
            r["psnr"], r["rmse"], r["bias"], r["max_error"] = (
                r["psnr_float"], number(f, "rmse"), number(f, "mean-error"), number(f, "max-error"))
            if check:
                r["best_shift_float"] = f.get("best-shift*", "")
                r["subpixel_shift_float"] = f.get("subpixel-shift-estimate*", "")
        else:
            r["psnr"], r["rmse"], r["bias"], r["max_error"] = (
                r["psnr_8bit"], r["rmse_8bit"], r["bias_8bit"], number(p, "max-error"))


# ---------------------------------------------------------------------------
# Analysis
# ---------------------------------------------------------------------------
def finite(x):
    return isinstance(x, (int, float)) and math.isfinite(x)


def pareto(points):
    """The (time, psnr) points not beaten by a faster point: increasing in
    both time and PSNR."""
    front, best = [], -math.inf
    for t, p in sorted((t, -p) for t, p in points if finite(t) and t > 0 and (finite(p) or p == math.inf)):
        if -p > best:
            front.append((t, -p))
            best = -p
    return front


def time_at(front, level):
    """(seconds, kind): the time to reach PSNR `level` on a Pareto front,
    log time linear in PSNR between the two points that bracket it. kind:
    'interpolated'; 'at most' when even the fastest point is better (the
    time is an upper bound); 'not reached' beyond the best point."""
    if not front or not finite(level):
        return None, "no data"
    if level == front[0][1]:
        return front[0][0], "interpolated"
    if level < front[0][1]:
        return front[0][0], "at most"
    for (t0, p0), (t1, p1) in zip(front, front[1:]):
        if p0 < level <= p1:
            if p1 == math.inf:
                return t1, "at most"
            w = (level - p0) / (p1 - p0)
            return math.exp(math.log(t0) + w * (math.log(t1) - math.log(t0))), "interpolated"
    return None, "not reached"


def describe_time(t):
    seconds, kind = t
    if seconds is None:
        return kind
    return f"{'≤ ' if kind == 'at most' else ''}{seconds:.3g} s"


def speedup(slow, fast, fast_name):
    """Speed-up of `fast` over `slow` (time_at results) with what the bounds
    allow: "≥" when fast's time is an upper bound, "≤" when slow's is."""
    (ts, ks), (tf, kf) = slow, fast
    if tf is None and ts is None:
        return "-"
    if tf is None:
        return f"{fast_name}: {kf}"
    if ts is None:
        return f"only {fast_name} reaches it" if ks == "not reached" else "-"
    ratio = ts / tf
    if ks == "at most" and kf == "at most":
        return f"~{ratio:.2g}x (both bounds)"
    if kf == "at most":
        return f"≥ {ratio:.2g}x"
    if ks == "at most":
        return f"≤ {ratio:.2g}x"
    return f"{ratio:.2g}x"


def headline(results):
    by = {r["name"]: r for r in results}
    levels = []
    fp = [r["psnr"] for r in results if r["family"] == "fixedpoint" and finite(r["psnr"])]
    levels.append(("(a) fixed point's best", max(fp) if fp else float("nan")))
    levels.append(("(b) GPU at 1 voxel", by.get("gpu-1", {}).get("psnr", float("nan"))))
    levels.append(("(c) our uniform at 1/2 voxel", by.get("uniform-1/2", {}).get("psnr", float("nan"))))
    fronts = {label: pareto([(r["seconds"], r["psnr"]) for r in results if r["family"] in fams])
              for label, fams in HEADLINE_FAMILIES}
    rows = []
    for label, level in levels:
        times = {name: time_at(front, level) for name, front in fronts.items()}
        rows.append({"level": label, "psnr": level, "times": times,
                     "adaptive_over_uniform": speedup(times["uniform"], times["adaptive"], "adaptive"),
                     "ours_over_fixedpoint": speedup(times["fixed point"], times["ours (fastest)"], "ours"),
                     "ours_over_gpu": speedup(times["GPU"], times["ours (fastest)"], "ours")})
    return rows


def memory_budget(r, volume_bytes, pixels):
    """Volume + preintegration table + 64 bytes per pixel (bytes)."""
    table = 0
    args = r["args"]
    if r["mapper"] == "apv" and "post-classification" not in args:
        q = r["depth_slices"] or 64
        n = r["table_size"] or 256
        paper_depths = "--quantization" in args and args[args.index("--quantization") + 1] == "paper"
        stored = q if paper_depths else (q + 3) // 4 * 4
        table = stored * n * n * 16
    return volume_bytes + table + 64 * pixels


def fit_constant(results):
    """Least squares frame time = a + b samples + c cells over our
    configurations (cells: the cells the samplers walked, from
    apvRenderVolume's cells-visited); a is the part of a frame that depends
    on neither."""
    import numpy as np
    pts = [(r["samples"], r["cells"], r["seconds"]) for r in results
           if r["mapper"] == "apv" and r["family"] != "today" and r["samples"] > 0
           and finite(r["seconds"])]
    if len(pts) < 4:
        return None
    x = np.array([p[0] for p in pts], float)
    c = np.array([p[1] for p in pts], float)
    y = np.array([p[2] for p in pts], float)
    A = np.vstack([np.ones_like(x), x, c]).T
    (a, b, k), *_ = np.linalg.lstsq(A, y, rcond=None)
    pred = A @ np.array([a, b, k])
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1 - float(np.sum((y - pred) ** 2)) / ss if ss > 0 else float("nan")
    return {"a": float(a), "b": float(b), "c": float(k), "r2": r2, "n": len(pts),
            "median_frame": float(np.median(y)), "share": float(a / np.median(y)),
            "note": "frame time = a + b samples + c cells visited"}


# ---------------------------------------------------------------------------
# Reports
# ---------------------------------------------------------------------------
def machine_header(command):
    try:
        uname = run(["uname", "-a"]).strip()
    except RuntimeError:
        uname = platform.platform()
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            m = re.search(r"^model name\s*:\s*(.*)$", f.read(), re.M)
            cpu = m.group(1) if m else cpu
    except OSError:
        pass
    try:
        commit = run(["git", "-C", ROOT, "rev-parse", "HEAD"]).strip()
        dirty = run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"]).strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except (RuntimeError, FileNotFoundError):
        commit = "unknown"
    return {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"), "uname": uname,
            "cpu": cpu, "cores": os.cpu_count(), "commit": commit, "command": command}


def header_lines(h):
    return [f"- date: {h['date']}", f"- machine: `{h['uname']}`", f"- CPU: {h['cpu']}, {h['cores']} cores",
            f"- commit: `{h['commit']}`", f"- reproduce: `{h['command']}`"]


def count(n, word):
    return f"{n} {word}{'' if n == 1 else 's'}"


def fmt(x, digits=2):
    if isinstance(x, str):
        return x
    if x is None:
        return "-"
    if x == math.inf:
        return "inf"
    return f"{x:.{digits}f}" if finite(x) else "-"


def write_csv(path, results):
    fields = ["name", "family", "mapper", "args", "seconds_median", "seconds_min", "seconds_max", "rounds",
              "samples", "psnr", "psnr_float", "psnr_8bit", "psnr_float_8bit", "rmse", "bias", "max_error",
              "rmse_8bit", "bias_8bit", "peak_resident_mb", "budget_mb", "best_shift", "subpixel_shift",
              "table_build_seconds", "error"]
    with atomic_open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(fields)
        for r in results:
            w.writerow([r["name"], r["family"], r["mapper"], " ".join(r["args"]), r["seconds"], r["seconds_min"],
                        r["seconds_max"], " ".join(f"{t:.4f}" for t in r["rounds"]), r["samples"], r["psnr"],
                        r["psnr_float"], r["psnr_8bit"], r["psnr_float_8bit"], r["rmse"], r["bias"],
                        r["max_error"], r["rmse_8bit"], r["bias_8bit"], r["peak_mb"], r.get("budget_mb"),
                        r["best_shift"] or "", r["subpixel_shift"] or "", r["table_build_seconds"],
                        r["error"] or ""])


def plot(path, title, results, references=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.transforms  # noqa: F401 (blended axes/data transforms)
    fig, ax = plt.subplots(figsize=(9.5, 5.5))
    for family, (legend, colour, marker, joined) in FAMILIES.items():
        pts = [r for r in results if r["family"] == family and finite(r["seconds"]) and finite(r["psnr"])]
        if not pts:
            continue
        xs = [r["seconds"] for r in pts]
        ys = [r["psnr"] for r in pts]
        ax.plot(xs, ys, linestyle="-" if joined and len(pts) > 1 else "none", color=colour, marker=marker,
                markersize=7, label=legend, alpha=0.9)
        for r in pts:
            ax.plot([r["seconds_min"], r["seconds_max"]], [r["psnr"], r["psnr"]], color=colour, linewidth=0.8,
                    alpha=0.6)
    ours8 = [r for r in results if r["mapper"] == "apv" and finite(r["psnr_8bit"]) and finite(r["seconds"])]
    if ours8:
        ax.scatter([r["seconds"] for r in ours8], [r["psnr_8bit"] for r in ours8], facecolors="none",
                   edgecolors="tab:blue", marker="o", s=30, linewidths=0.7, label="ours, 8-bit PNG (same runs)")
    edge = matplotlib.transforms.blended_transform_factory(ax.transAxes, ax.transData)
    ax.axhline(EIGHT_BIT_CAP_DB, color="0.6", linestyle=":", linewidth=1)
    ax.text(0.005, EIGHT_BIT_CAP_DB, f"8-bit rounding alone ({EIGHT_BIT_CAP_DB:.1f} dB)", transform=edge,
            fontsize=7, color="0.4", va="bottom")
    for label, value in references:
        if finite(value):
            ax.axhline(value, color="0.8", linewidth=0.8, zorder=0)
            ax.text(0.995, value, label, transform=edge, fontsize=6, color="0.45", ha="right", va="bottom")
    ax.set_xscale("log")
    ax.set_xlabel("frame time (s, median over rounds; bars: lowest to highest round)")
    ax.set_ylabel("PSNR against the converged reference (dB)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def scene_report(name, info, results, reference, head, fit, header, o, size):
    lines = [f"# Accuracy–time study: {name}", ""] + header_lines(header) + [""]
    ref_rms = reference.get("convergence_rms")
    lines += [
        f"Scene `{info['scene_file']}`, {size} pixels, volume {info['dims']} "
        f"(smallest spacing {info['min_spacing']:.6g}, {info['volume_bytes'] / 2**20:.1f} MiB), "
        f"{count(o.threads, 'thread')}; every configuration run in {count(o.rounds, 'round')}, interleaved, "
        f"each run {count(o.repeat, 'frame')}; a run's time is its median frame (whole `vtkRenderWindow::Render`); the table "
        f"gives the median over the rounds and the lowest and highest round.", "",
        f"Reference: `apvReference`, midpoint rule at {reference['step_voxels']:g} voxel "
        f"({reference['step_world']:.4g} world units), RMS change on the last halving "
        f"{fmt(ref_rms, 8) if ref_rms is not None else 'not checked (coarse smoke reference)'}"
        f"{'' if ref_rms is None else ' (target ' + format(reference.get('target_rms'), 'g') + ')'}, "
        f"{reference['seconds']:.1f} s{' (cached)' if reference.get('cached') else ''}: `{reference['path']}`.", ""]
    if reference.get("converged") is False:
        lines += [f"**Warning: the reference did not converge** (RMS change {ref_rms:.3g} is not below "
                  f"{reference.get('target_rms'):g}): PSNRs above about {10 * math.log10(1 / ref_rms ** 2):.0f} dB "
                  f"measure the reference's own error.", ""]
    lines += ["## Headline: time to reach equal error", "",
              "Time for each family to reach the PSNR level, interpolated on the family's Pareto front (log time "
              "linear in PSNR between the two points bracketing the level; never extrapolated: \"not reached\"; "
              "\"≤\": even the family's fastest point is better, so its time is an upper bound). Ours are scored "
              "on the float image, VTK's mappers on their 8-bit PNG read-back.", "",
              "| level | PSNR (dB) | uniform | adaptive | adaptive over uniform | ours (fastest) | fixed point "
              "| ours over fixed point | GPU | ours over GPU |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for h in head:
        t = h["times"]
        lines.append(f"| {h['level']} | {fmt(h['psnr'])} | {describe_time(t['uniform'])} | "
                     f"{describe_time(t['adaptive'])} | {h['adaptive_over_uniform']} | "
                     f"{describe_time(t['ours (fastest)'])} | {describe_time(t['fixed point'])} | "
                     f"{h['ours_over_fixedpoint']} | {describe_time(t['GPU'])} | {h['ours_over_gpu']} |")
    lines += [""]

    # Against the code before this work, run side by side (--today-build).
    today = [r for r in results if r["family"] == "today" and finite(r["psnr"])]
    if today:
        ours = pareto([(r["seconds"], r["psnr"]) for r in results if r["family"] in OUR_FAMILIES])
        lines += [f"## Against {FAMILIES['today'][0].split(' (')[0]}", "",
                  "The same scene, image and threads, in the same interleaved rounds, with the renderer "
                  "built from the code before this work (`--today-build`). The last column is the time our "
                  "fastest configuration needs for the same PSNR, as a fraction of the old one.", "",
                  "| old configuration | PSNR (dB) | old time (s) | ours at that PSNR | ours / old |",
                  "| --- | ---: | ---: | ---: | ---: |"]
        for r in today:
            t, kind = time_at(ours, r["psnr"])
            ratio = "-" if t is None else f"{'≤ ' if kind == 'at most' else ''}{t / r['seconds']:.2f}"
            lines.append(f"| {r['name']} | {fmt(r['psnr'])} | {r['seconds']:.3g} | "
                         f"{describe_time((t, kind))} | {ratio} |")
        lines += [""]

    # Alignment.
    checked = [r for r in results if r["best_shift"] is not None]
    bad = [r for r in checked if r["best_shift"].strip() not in ("0 0", "")]
    lines += ["## Pixel alignment", "",
              f"Integer shift in [-{SHIFT_SEARCH}, {SHIFT_SEARCH}]^2 of least RMSE against the reference (x right, "
              "y up), and a rough sub-pixel estimate (a parabola through the MSE at the best shift and its "
              "neighbours). It does not see a scaling of the image about its centre, which shows in the sub-pixel "
              "estimate and in a PNG much worse than its float image.", ""]
    if bad:
        lines += ["**Warning: misaligned images:** " + ", ".join(f"{r['name']} ({r['best_shift']})" for r in bad), ""]
    lines += ["| configuration | image | best shift | sub-pixel estimate | PSNR at best shift |",
              "| --- | --- | --- | --- | ---: |"]
    for r in checked:
        lines.append(f"| {r['name']} | PNG | {r['best_shift']} | {r['subpixel_shift']} | "
                     f"{fmt(r.get('psnr_at_best_shift'))} |")
        if r.get("best_shift_float"):
            lines.append(f"| {r['name']} | EXR | {r['best_shift_float']} | {r['subpixel_shift_float']} | - |")
    lines += [""]

    # 8-bit.
    ours = [r for r in results if r["mapper"] == "apv" and finite(r["psnr_float"])]
    if ours:
        gap = [r["psnr_float_8bit"] - r["psnr_8bit"] for r in ours if finite(r["psnr_8bit"])]
        lines += ["## 8-bit images", "",
                  f"Rounding to 8 bits alone caps the PSNR near {EIGHT_BIT_CAP_DB:.1f} dB (an error uniform in "
                  "±1/510 has RMSE 1/(255 √12)); black background pixels round exactly, so a real image's cap is "
                  "somewhat higher. Column \"float as 8-bit\" is our float image rounded to 8 bits (a perfect 8-bit "
                  "display of it); \"8-bit PNG\" is the window read-back of the same run. "
                  + (f"The read-back is {min(gap):.1f} to {max(gap):.1f} dB below the rounded float image: more "
                     "than rounding (see README: the ray-cast image display helper's texture coordinates)."
                     if gap and max(gap) > 1.0 else ""), ""]

    # Memory.
    lines += ["## Memory", "",
              "Peak resident set of the process against volume + preintegration table + 64 bytes per pixel "
              "(the process also holds VTK, the OpenGL context and, for VTK's mappers, their own structures).", "",
              "| configuration | peak resident (MB) | budget (MB) | peak - budget (MB) | peak / budget |",
              "| --- | ---: | ---: | ---: | ---: |"]
    for r in results:
        if finite(r["peak_mb"]) and r.get("budget_mb"):
            lines.append(f"| {r['name']} | {r['peak_mb']:.0f} | {r['budget_mb']:.0f} | "
                         f"{r['peak_mb'] - r['budget_mb']:.0f} | {r['peak_mb'] / r['budget_mb']:.2f} |")
    lines += [""]

    # Fit.
    lines += ["## Frame time against work", ""]
    if fit:
        lines += [f"Least squares over our {fit['n']} configurations: frame time = {fit['a']:.3g} s + "
                  f"{fit['b'] * 1e9:.3g} ns x samples + {fit.get('c', 0.0) * 1e9:.3g} ns x cells visited "
                  f"(R² {fit['r2']:.2f}); the constant term is "
                  f"{100 * fit['share']:.0f}% of the median frame ({fit['median_frame']:.3g} s). {fit['note']}.", ""]
    else:
        lines += ["Too few of our configurations for a fit.", ""]

    lines += ["## All configurations", "",
              "PSNR: ours on the float image, VTK's mappers on the 8-bit PNG; bias = mean of image minus "
              "reference (RGB); shift: best integer shift of the PNG (checked runs).", "",
              "| configuration | family | frame time (s) | spread (s) | samples | cells visited | PSNR (dB) | "
              "PSNR 8-bit PNG | PSNR float as 8-bit | RMSE | bias | peak MB | shift |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in results:
        if r["error"]:
            lines.append(f"| {r['name']} | {r['family']} | failed: {r['error'][:80]} |  |  |  |  |  |  |  |  |  |  |")
            continue
        lines.append(
            f"| {r['name']} | {r['family']} | {fmt(r['seconds'], 3)} | {fmt(r['seconds_min'])}-{fmt(r['seconds_max'])} | "
            f"{r['samples'] or '-'} | {r.get('cells') or '-'} | {fmt(r['psnr'])} | {fmt(r['psnr_8bit'])} | {fmt(r['psnr_float_8bit'])} | "
            f"{fmt(r['rmse'], 5)} | {r['bias']:+.5f} | {fmt(r['peak_mb'], 0)} | {r['best_shift'] or ''} |"
            if finite(r["bias"]) else
            f"| {r['name']} | {r['family']} | {fmt(r['seconds'], 3)} | - | - | - | - | - | - | - | - | - | |")
    lines += ["", f"Arguments of each configuration: `{name}.csv`. Plot: `{name}.png`.", ""]
    return "\n".join(lines)


def summary(out, header):
    """OUT/README.md from every SCENE.json in OUT."""
    lines = ["# Accuracy–time study: summary", ""] + header_lines(header) + [""]
    lines += ["Per scene: the time to reach equal error (PSNR levels: (a) fixed point's best, (b) the GPU mapper at "
              "1 voxel, (c) our uniform sampling at 1/2 voxel) on each family's Pareto front, and the speed-ups. "
              "Details, all configurations and plots in each scene's report.", ""]
    for file in sorted(os.listdir(out)):
        if not file.endswith(".json") or file == "scaling.json":
            continue
        with open(os.path.join(out, file)) as f:
            data = json.load(f)
        name = data["scene"]
        lines += [f"## [{name}]({name}.md)", "", f"{data['size']} pixels, {count(data['threads'], 'thread')}, "
                  f"{count(data['rounds'], 'round')} of {count(data['repeat'], 'frame')}, run {data['header']['date']} at "
                  f"`{data['header']['commit'][:12]}`; reference {data['reference']['step_voxels']:g} voxel"
                  + ("" if data["reference"].get("converged", True) else " (**not converged**)") + ".", "",
                  "| level | PSNR (dB) | adaptive over uniform | ours over fixed point | ours over GPU |",
                  "| --- | ---: | ---: | ---: | ---: |"]
        for h in data["headline"]:
            lines.append(f"| {h['level']} | {fmt(h['psnr'])} | {h['adaptive_over_uniform']} | "
                         f"{h['ours_over_fixedpoint']} | {h['ours_over_gpu']} |")
        lines += ["", f"![{name}]({name}.png)", ""]
    if os.path.exists(os.path.join(out, "scaling.md")):
        lines += ["## Scaling", "", "[Frame time against image size, volume size and threads](scaling.md).", ""]
    write_text(os.path.join(out, "README.md"), "\n".join(lines))


# ---------------------------------------------------------------------------
# One scene
# ---------------------------------------------------------------------------
def study_scene(tools, scene_path, configs, o, header, log):
    name = os.path.splitext(os.path.basename(scene_path))[0]
    scene, _ = read_scene(scene_path)
    size = o.size or "x".join(str(v) for v in scene.get("image_size", [512, 512]))
    width, height = (int(v) for v in size.split("x"))
    info = tools.volume_info(scene_path)
    info["scene_file"] = os.path.relpath(scene_path, ROOT)
    reference = reference_for(tools, scene_path, name, size, o.threads, o.quick,
                              os.path.join(tools.build, "study-reference"), log)
    if reference.get("converged") is False:
        log(f"{name}: WARNING: the reference did not converge (RMS change {reference['convergence_rms']:.3g})")
    run_dir = os.path.join(tools.build, "study-runs", safe(name) + ("-quick" if o.quick else ""))
    results = run_configurations(tools, scene_path, configs, info["min_spacing"], size, o, run_dir, log,
                                 label=f"{name} ")
    background = scene.get("background", [0.0, 0.0, 0.0])
    ours_checked = "uniform-1/2" if any(r["name"] == "uniform-1/2" for r in results) else next(
        (r["name"] for r in results if r["mapper"] == "apv"), None)
    score(tools, results, reference["path"], background, ours_checked)
    for r in results:
        r["budget_mb"] = memory_budget(r, info["volume_bytes"], width * height) / 2 ** 20
    head = headline(results)
    fit = fit_constant(results)
    for r in results:
        if r["best_shift"] and r["best_shift"].strip() != "0 0":
            log(f"{name}: WARNING: {r['name']} is best aligned at shift {r['best_shift']}")
    base = os.path.join(o.out, name)
    write_csv(base + ".csv", results)
    write_text(base + ".md", scene_report(name, info, results, reference, head, fit, header, o, size))
    plot(base + ".png", f"{name}: PSNR against frame time ({size}, {o.threads} threads)", results,
         [(h["level"], h["psnr"]) for h in head])
    keep = ("name", "family", "mapper", "args", "seconds", "seconds_min", "seconds_max", "rounds", "samples",
            "psnr", "psnr_float", "psnr_8bit", "psnr_float_8bit", "rmse", "bias", "max_error", "peak_mb",
            "budget_mb", "best_shift", "subpixel_shift", "error", "command")
    data = {"scene": name, "size": size, "threads": o.threads, "rounds": o.rounds, "repeat": o.repeat,
            "header": header, "volume": info, "reference": reference, "headline": head, "fit": fit,
            "results": [{k: r.get(k) for k in keep} for r in results]}
    write_text(base + ".json", json.dumps(data, indent=1, default=str, allow_nan=True))
    log(f"{name}: wrote {base}.csv, .md, .png, .json")
    return data


# ---------------------------------------------------------------------------
# Scaling
# ---------------------------------------------------------------------------
def scaling(tools, configs, o, header, log):
    by_name = {c[0]: c for c in configs}
    chosen = [by_name[n] for n in SCALING["configurations"] if n in by_name]
    scene_path = os.path.join(ROOT, "Testing", "Scenes", SCALING["scene"] + ".json")
    work = os.path.join(tools.build, "study-scaling")
    os.makedirs(work, exist_ok=True)
    rows = []

    def measure(kind, value, scene_file, size, threads):
        info = tools.volume_info(scene_file)
        saved = o.threads
        o.threads = threads
        try:
            res = run_configurations(tools, scene_file, chosen, info["min_spacing"], size, o,
                                     os.path.join(work, safe(f"{kind}-{value}")), log, label=f"{kind} {value}: ")
        finally:
            o.threads = saved
        for r in res:
            rows.append({"kind": kind, "value": value, "name": r["name"], "seconds": r["seconds"],
                         "seconds_min": r["seconds_min"], "seconds_max": r["seconds_max"], "samples": r["samples"],
                         "cells": r.get("cells", 0),
                         "peak_mb": r["peak_mb"], "error": r["error"]})

    scene, _ = read_scene(scene_path)
    base_size = o.size or "x".join(str(v) for v in scene.get("image_size", [512, 512]))
    for s in SCALING["image_sizes"]:
        measure("image", s, scene_path, f"{s}x{s}", o.threads)
    for d in SCALING["volume_dims"]:
        copy = dict(scene)
        copy["volume"] = dict(scene["volume"], dims=[d, d, d])
        path = os.path.join(work, f"{SCALING['scene']}-{d}.json")
        write_text(path, json.dumps(copy, indent=1))
        measure("volume", d, path, base_size, o.threads)
    for t in SCALING["threads"]:
        measure("threads", t, scene_path, base_size, t)

    lines = ["# Accuracy–time study: scaling", ""] + header_lines(header) + [""]
    lines += [f"Scene {SCALING['scene']}; configurations {', '.join(SCALING['configurations'])} (sample distances "
              f"in voxels of each volume); {count(o.rounds, 'interleaved round')} of {count(o.repeat, 'frame')}; "
              f"median frame time "
              f"over the rounds, spread lowest-highest. Image size at {base_size} for the volume and thread rows; "
              f"{o.threads} threads except in the thread rows.", ""]
    titles = {"image": "image size (pixels per side)", "volume": "volume size (points per side)",
              "threads": "threads"}
    for kind in ("image", "volume", "threads"):
        lines += [f"## Frame time against {titles[kind]}", "",
                  "| " + titles[kind] + " | configuration | frame time (s) | spread (s) | samples | cells visited | peak MB |",
                  "| ---: | --- | ---: | ---: | ---: | ---: | ---: |"]
        for r in rows:
            if r["kind"] == kind:
                lines.append(f"| {r['value']} | {r['name']} | {fmt(r['seconds'], 3)} | {fmt(r['seconds_min'])}-"
                             f"{fmt(r['seconds_max'])} | {r['samples'] or '-'} | {r['cells'] or '-'} | {fmt(r['peak_mb'], 0)} |"
                             if not r["error"] else f"| {r['value']} | {r['name']} | failed: {r['error'][:80]} | | | | |")
        lines += [""]
    fits = []
    for file in sorted(os.listdir(o.out)):
        if file.endswith(".json") and file != "scaling.json":
            with open(os.path.join(o.out, file)) as f:
                d = json.load(f)
            if d.get("fit"):
                fits.append((d["scene"], d["fit"]))
    lines += ["## Constant term of the frame time", "",
              "Least squares frame time = a + b x samples + c x cells visited over all of our configurations of "
              "each scene studied in this folder (both counts are printed by apvRenderVolume).", "",
              "| scene | a (s) | b (ns / sample) | c (ns / cell visited) | R² | a / median frame |",
              "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for name, f in fits:
        lines.append(f"| {name} | {f['a']:.3g} | {f['b'] * 1e9:.3g} | {f.get('c', 0.0) * 1e9:.3g} | {f['r2']:.2f} | "
                     f"{100 * f['share']:.0f}% |")
    if not fits:
        lines.append("| (no scene studied in this folder yet) | | | | | |")
    lines += ["", "![scaling](scaling.png)", ""]
    write_text(os.path.join(o.out, "scaling.md"), "\n".join(lines))
    write_text(os.path.join(o.out, "scaling.json"), json.dumps({"header": header, "rows": rows}, indent=1))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for ax, kind in zip(axes, ("image", "volume", "threads")):
        for name in SCALING["configurations"]:
            pts = [(r["value"], r["seconds"]) for r in rows if r["kind"] == kind and r["name"] == name
                   and finite(r["seconds"])]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=name)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel(titles[kind])
        ax.set_ylabel("frame time (s)")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{SCALING['scene']}: frame time scaling", fontsize=10)
    fig.tight_layout()
    save_figure(fig, os.path.join(o.out, "scaling.png"), dpi=100)
    plt.close(fig)
    log(f"wrote {os.path.join(o.out, 'scaling.md')} and scaling.png")


# ---------------------------------------------------------------------------
# The smoke run's checks
# ---------------------------------------------------------------------------
def check_quick(out, data):
    problems = []
    base = os.path.join(out, data["scene"])
    for ext in (".csv", ".md", ".png"):
        if not os.path.exists(base + ext) or os.path.getsize(base + ext) == 0:
            problems.append(f"{base}{ext} was not written")
    by = {r["name"]: r for r in data["results"]}
    for r in data["results"]:
        if r["error"]:
            problems.append(f"{r['name']} failed: {r['error']}")
        elif not finite(r["psnr"]):
            problems.append(f"{r['name']}: PSNR {r['psnr']} is not finite")
    fine, coarse = by.get("uniform-1/4", {}).get("psnr"), by.get("uniform-2", {}).get("psnr")
    if finite(fine) and finite(coarse) and not fine > coarse:
        problems.append(f"uniform at 1/4 voxel ({fine:.2f} dB) does not beat 2 voxels ({coarse:.2f} dB)")
    return problems


# ---------------------------------------------------------------------------
def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build", help="the build folder (bin/apvRenderVolume, apvReference, ...)")
    p.add_argument("--out", default="docs/study", help="where the reports go")
    p.add_argument("--scenes", default="", help="comma-separated scene names (Testing/Scenes/NAME.json) or paths")
    p.add_argument("--rounds", type=int, default=3, help="interleaved runs of every configuration")
    p.add_argument("--repeat", type=int, default=3, help="frames per run (a run's time: the median frame)")
    p.add_argument("--threads", type=int, default=2, help="threads for every mapper (and the reference)")
    p.add_argument("--size", default="", help="image size WxH instead of each scene's")
    p.add_argument("--configs", default="", help="JSON file of extra configurations or arguments")
    p.add_argument("--only", default="", help="comma-separated configuration names or families to run")
    p.add_argument("--quick", action="store_true", help="the CI smoke run (see above)")
    p.add_argument("--today-build", default="", help="a build of the code before this work: its "
                   "renderer also runs TODAY_CONFIGURATIONS, interleaved with the others")
    p.add_argument("--today-label", default="", help="what --today-build was built from, for the "
                   "reports (default: landed main before this study)")
    p.add_argument("--scaling", action="store_true", help="only the scaling figures (OUT/scaling.md, .png)")
    o = p.parse_args()
    if o.today_label:
        FAMILIES["today"] = (f"{o.today_label} (same scene, same run)",) + FAMILIES["today"][1:]

    command = shlex.join(["/usr/bin/python3", os.path.relpath(os.path.abspath(__file__), ROOT)] + sys.argv[1:])
    if not os.environ.get("DISPLAY"):
        # One X server for the whole study (the renderers draw into windows);
        # large enough for the scaling run's 2048^2 window.
        screen = "-screen 0 2100x2100x24 -noreset" if o.scaling else "-screen 0 1280x1024x24 -noreset"
        os.execvp("xvfb-run", ["xvfb-run", "-a", "-s", screen, sys.executable, os.path.abspath(__file__)]
                  + sys.argv[1:])

    if o.quick:
        o.rounds, o.repeat = 1, 1
        o.size = o.size or "128x128"
    tools = Tools(o.build, o.today_build)
    configs = list(CONFIGURATIONS)
    if o.today_build:
        configs += TODAY_CONFIGURATIONS
    if o.configs:
        configs = load_configs(o.configs, configs)
    if o.quick:
        configs = [c for c in configs if c[0] in QUICK_CONFIGURATIONS]
    if o.only:
        only = set(o.only.split(","))
        configs = [c for c in configs if c[0] in only or c[1] in only]
        if not configs:
            raise SystemExit(f"--only {o.only}: no such configuration or family")
    os.makedirs(o.out, exist_ok=True)
    header = machine_header(command)

    def log(message):
        print(message, flush=True)

    if o.scaling:
        scaling(tools, configs, o, header, log)
        summary(o.out, header)
        return 0

    scenes_dir = os.path.join(ROOT, "Testing", "Scenes")
    names = [s for s in o.scenes.split(",") if s] or (
        ["marschner_lobb"] if o.quick else sorted(f[:-5] for f in os.listdir(scenes_dir) if f.endswith(".json")))
    paths = [n if n.endswith(".json") else os.path.join(scenes_dir, n + ".json") for n in names]
    for path in paths:
        if not os.path.exists(path):
            raise SystemExit(f"no scene file {path}")
    problems = []
    for path in paths:
        data = study_scene(tools, path, configs, o, header, log)
        if o.quick:
            problems += check_quick(o.out, data)
    summary(o.out, header)
    log(f"wrote {os.path.join(o.out, 'README.md')}")
    if problems:
        for m in problems:
            print(f"FAILED: {m}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
