"""Renders a scene file through ParaView's own pipeline: the plugin's Volume
Scene Reader, the Adaptive Preintegrated Volume representation, a render
view and SaveScreenshot, plus the mapper's OpenEXR image (RGBA, depth,
samples per ray).

    pvbatch render_scene.py SCENE.json --output PREFIX
    mpiexec -n K pvbatch render_scene.py SCENE.json --output PREFIX

writes PREFIX.png and PREFIX.exr. Under K processes each reads its piece of
the volume, and the mapper composites the pieces itself (not ParaView's
redistribution); the image matches `apvRenderVolume --scene-file SCENE.json`
(tested: ParaView.RenderScene.*).
"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import apv_paraview  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", help="the scene file (JSON)")
    parser.add_argument("--output", required=True, help="PREFIX of PREFIX.png and PREFIX.exr")
    parser.add_argument("--plugin", default=None, help="the plugin library")
    parser.add_argument("--repeat", type=int, default=1,
                        help="renders before the screenshot (the last is timed)")
    apv_paraview.add_representation_options(parser)
    args = parser.parse_args()

    apv_paraview.load_plugin(args.plugin)
    import paraview.simple as pvs
    reader, view, display = apv_paraview.show_scene(args.scene)
    apv_paraview.apply_representation_options(display, args)
    seconds = 0.0
    for _ in range(max(1, args.repeat)):
        start = time.perf_counter()
        pvs.Render(view)
        seconds = time.perf_counter() - start
    apv_paraview.save_screenshot(args.output + ".png", view, view.ViewSize)
    mapper = apv_paraview.adaptive_mapper(display)
    if not mapper.WriteOpenEXR(args.output + ".exr"):
        raise SystemExit("cannot write the OpenEXR image '%s.exr'" % args.output)
    print("processes: %d" % apv_paraview.process_count())
    print("frame-seconds: %.4f" % seconds)
    print("samples: %d" % mapper.GetLastNumberOfSamples())
    # Lit or with a gradient opacity, on one process or distributed.
    print("gradients: %s" % ("evaluated" if mapper.GetLastNumberOfGradientEvaluations() > 0
                             else "none"))
    print("png: %s.png" % args.output)
    print("exr: %s.exr" % args.output)


if __name__ == "__main__":
    main()
