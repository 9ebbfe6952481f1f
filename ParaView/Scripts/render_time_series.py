"""Renders every time step of a time series with the Adaptive Preintegrated
Volume representation, one PNG per step:

    mpiexec -n K pvbatch render_time_series.py --output PREFIX
        [--data DIR/spcth.0] [--array NAME] [--dimensions 64]

By default the series is the CTH shock-physics run of ../shared/data
(SpyPlot, block-structured AMR, 9 steps), read by ParaView's SpyPlot reader
and resampled to image data (ParaView's Resample To Image,
--dimensions^3 points) because the mapper renders image data. The colour
and opacity maps are fixed over the whole series (the array's range at the
first step), so that the steps compare. Writes PREFIX_t<step>.png.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import apv_paraview  # noqa: E402

DEFAULT_DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                            "shared", "data", "vtk-classic", "spcth", "spcth.0")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--output", required=True, help="PREFIX of PREFIX_t<step>.png")
    parser.add_argument("--data", default=os.path.normpath(DEFAULT_DATA))
    parser.add_argument("--array", default="Material volume fraction - 3")
    parser.add_argument("--dimensions", type=int, default=64)
    parser.add_argument("--steps", type=int, default=0, help="render the first N steps (0: all)")
    parser.add_argument("--size", type=int, nargs=2, default=[400, 400])
    parser.add_argument("--plugin", default=None)
    apv_paraview.add_representation_options(parser)
    args = parser.parse_args()
    if not os.path.isfile(args.data):
        raise SystemExit("no time series at '%s' (pass --data)" % args.data)

    apv_paraview.load_plugin(args.plugin)
    import paraview.simple as pvs
    series = pvs.OpenDataFile(args.data)
    if series is None:
        raise SystemExit("ParaView has no reader for '%s'" % args.data)
    if "CellArrays" in series.ListProperties():
        if args.array not in series.GetProperty("CellArrays").Available:
            raise SystemExit("'%s' has no cell array '%s'; it has: %s" % (
                args.data, args.array, ", ".join(series.GetProperty("CellArrays").Available)))
        series.CellArrays = [args.array]
    times = list(series.TimestepValues) if series.TimestepValues else [0.0]
    if args.steps > 0:
        times = times[:args.steps]
    image = pvs.ResampleToImage(Input=series)
    image.SamplingDimensions = [args.dimensions] * 3

    view = pvs.CreateView("RenderView")
    view.ViewSize = list(args.size)
    apv_paraview.prepare_view(view, [0.0, 0.0, 0.0])
    image.UpdatePipeline(times[0])
    display = pvs.Show(image, view)
    display.SetRepresentationType(apv_paraview.REPRESENTATION)
    pvs.ColorBy(display, ("POINTS", args.array))
    low, high = image.PointData[args.array].GetRange()
    high = high if high > low else low + 1.0
    apv_paraview.apply_transfer_function(display, args.array, {
        "scalar_opacity_unit_distance": 1.0,
        "opacity_points": [[low, 0.0], [low + 0.3 * (high - low), 0.0], [high, 0.6]],
        "color_points": [[low, 0.1, 0.2, 0.9], [0.5 * (low + high), 0.9, 0.9, 0.9],
                         [high, 1.0, 0.4, 0.1]],
    })
    apv_paraview.apply_representation_options(display, args)
    view.CameraPosition = [-60.0, -90.0, 110.0]
    view.CameraFocalPoint = [25.0, 25.0, 25.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.ResetCamera()
    pvs._DisableFirstRenderCameraReset()
    for step, time in enumerate(times):
        view.ViewTime = time
        pvs.Render(view)
        path = "%s_t%d.png" % (args.output, step)
        apv_paraview.save_screenshot(path, view, view.ViewSize)
        print("step %d time %g: %s" % (step, time, path))
    print("processes: %d" % apv_paraview.process_count())
    print("steps: %d" % len(times))


if __name__ == "__main__":
    main()
