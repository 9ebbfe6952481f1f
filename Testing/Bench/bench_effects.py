#!/usr/bin/python3
"""What each effect costs: frame time with lighting and gradient opacity on
and off, ours against vtkFixedPointVolumeRayCastMapper with the same effects.
Measured, not asserted.

    /usr/bin/python3 Testing/Bench/bench_effects.py --build build --out docs/bench \\
        [--scenes cranium,richtmyer_meshkov] [--rounds 3] [--repeat 3] [--threads 2] [--size 512x512]

For each scene file (Testing/Scenes/NAME.json) it writes variants that add
  - lighting: shade on, ambient 0.2, diffuse 0.7, specular 0.3, power 20;
  - gradient opacity: factor 0 at magnitude 0 rising to 1 at 5% of the
    data's value range per voxel (flat insides fade, edges stay);
  - both;
  - opaque geometry: the plain scene with an opaque sphere at the volume's
    centre (apvRenderVolume --geometry sphere), which every mapper
    intermixes per pixel (IntermixIntersectingGeometry for both CPU mappers);
and renders every variant with our mapper (adaptive default; uniform at 1/2
voxel) and fixed point at 1/2 voxel, --rounds times INTERLEAVED (every
configuration once per round). A run's time is its median frame
(apvRenderVolume --repeat). It reports, per mapper, each effect's frame
time over the same mapper's plain frame: the median over the rounds and the
spread (min to max) of the per-round ratios, which cancel most of the
shared machine's drift. Writes OUT/effects.md and OUT/effects.json.
"""
import argparse
import datetime
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

from atomic_write import write_text

EFFECTS = {
    "plain": {},
    "lit": {"shade": True, "ambient": 0.2, "diffuse": 0.7, "specular": 0.3, "specular_power": 20.0},
    "gradient opacity": "GO",
    "lit + gradient opacity": "LIT+GO",
    "opaque sphere": {},
}
# Effects that are not scene keys: the command line's options for them.
EFFECT_OPTIONS = {"opaque sphere": ["--geometry", "sphere"]}


def variant(scene, effect, span):
    """The scene dict with the effect's keys (span: the data's value range)."""
    tf = dict(scene["transfer_function"])
    go = {"gradient_opacity_points": [[0.0, 0.0], [0.05 * span, 1.0]]}
    keys = EFFECTS[effect]
    if keys == "GO":
        keys = go
    elif keys == "LIT+GO":
        keys = dict(EFFECTS["lit"], **go)
    tf.update(keys)
    out = dict(scene, transfer_function=tf)
    return out


def run(tools, scene_file, mapper, size, threads, repeat, prefix):
    cmd = [tools, "--scene-file", scene_file, "--size", size, "--threads", str(threads),
           "--repeat", str(repeat), "--output", prefix] + mapper
    if not os.environ.get("DISPLAY"):
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 -noreset"] + cmd
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=1800).stdout
    values = dict(re.findall(r"^([a-z-]+): (\S+)", text, re.M))
    return float(values["render-seconds-median"]), " ".join(cmd)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--scenes", default="cranium,richtmyer_meshkov")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--size", default="512x512")
    o = p.parse_args()
    source = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    tool = os.path.join(os.path.abspath(o.build), "bin", "apvRenderVolume")
    mappers = {
        "ours, adaptive": ["--mapper", "apv"],
        "ours, uniform 1/2 voxel": ["--mapper", "apv", "--sampling", "uniform"],
        "fixed point, 1/2 voxel": ["--mapper", "fixedpoint"],
    }
    work = tempfile.mkdtemp(prefix="apv-effects-")
    try:
        results, commands = measure(o, tool, source, mappers, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)  # the variants and every frame's images
    report(o, results, commands)


def measure(o, tool, source, mappers, work):
    results = {}
    commands = {}
    for name in o.scenes.split(","):
        path = os.path.join(source, "Testing", "Scenes", name + ".json")
        with open(path) as f:
            scene = json.load(f)
        # Variants are written elsewhere: a file path relative to the scene must stay valid
        # (analytic volumes, such as marschner-lobb, have none).
        volume = scene["volume"].get("file")
        if volume and not os.path.isabs(volume):
            scene["volume"]["file"] = os.path.normpath(os.path.join(os.path.dirname(path), volume))
        # Half a voxel, in world units, for the uniform configurations.
        info = subprocess.run([tool, "--scene-file", path, "--print-volume-info"], check=True,
                              capture_output=True, text=True).stdout
        spacing = float(re.search(r"^min-spacing: (\S+)", info, re.M).group(1))
        low, high = map(float, re.search(r"^scalar-range: (\S+) (\S+)", info, re.M).groups())
        files = {}
        for effect in EFFECTS:
            files[effect] = os.path.join(work, "%s-%s.json" % (name, effect.replace(" ", "_").replace("+", "and")))
            with open(files[effect], "w") as f:
                json.dump(variant(scene, effect, high - low), f, indent=1)
        # The uniform steps at half of this scene's smallest voxel spacing.
        configs = {mapper: args + (["--sample-distance", repr(0.5 * spacing)] if "1/2 voxel" in mapper else [])
                   for mapper, args in mappers.items()}
        for r in range(o.rounds):
            for mapper, args in configs.items():
                for effect, scene_file in files.items():
                    prefix = os.path.join(work, "%s-%d" % (name, r))
                    seconds, cmd = run(tool, scene_file, args + EFFECT_OPTIONS.get(effect, []), o.size,
                                       o.threads, o.repeat, prefix)
                    results.setdefault(name, {}).setdefault(mapper, {}).setdefault(effect, []).append(seconds)
                    commands.setdefault(name, {}).setdefault(mapper, {})[effect] = cmd
                    print("%s round %d, %s, %s: %.3f s" % (name, r + 1, mapper, effect, seconds), flush=True)
    return results, commands


def report(o, results, commands):
    lines = ["# What each effect costs", "",
             "Measured %s on this machine (%s), %s, %d threads, %d interleaved rounds of %d frames "
             "each; a run's time is its median frame. Ratios are per round (effect over the same "
             "mapper's plain frame in that round): median, and min to max." % (
                 datetime.date.today().isoformat(), os.uname().nodename, o.size, o.threads, o.rounds, o.repeat),
             "", "Reproduce: `/usr/bin/python3 Testing/Bench/bench_effects.py --build build --out OUT "
             "--scenes %s --rounds %d --repeat %d --threads %d --size %s`" % (
                 o.scenes, o.rounds, o.repeat, o.threads, o.size), ""]
    summary = {}
    for name, by_mapper in results.items():
        lines += ["## " + name, "", "| mapper | effect | frame (s), median | over plain | spread |",
                  "|---|---|---:|---:|---|"]
        for mapper, by_effect in by_mapper.items():
            plain = by_effect["plain"]
            for effect, times in by_effect.items():
                ratios = [t / b for t, b in zip(times, plain)]
                summary.setdefault(name, {}).setdefault(mapper, {})[effect] = {
                    "seconds": times, "ratios": ratios, "command": commands[name][mapper][effect]}
                lines.append("| %s | %s | %.3f | %.2fx | %.2f-%.2f |" % (
                    mapper, effect, statistics.median(times), statistics.median(ratios),
                    min(ratios), max(ratios)))
        lines.append("")
    os.makedirs(o.out, exist_ok=True)
    for path, text in ((os.path.join(o.out, "effects.md"), "\n".join(lines) + "\n"),
                       (os.path.join(o.out, "effects.json"), json.dumps(summary, indent=1) + "\n")):
        write_text(path, text)
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
