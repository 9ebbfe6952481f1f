"""Partitions a scene's volume with the Entropy Partitioner, writes the
patches with their metadata, reads them back with the Entropy Patch Reader
(each process its own share, assigned from the metadata alone) and renders
them with the Adaptive Preintegrated Volume representation, all through
ParaView's pipeline:

    mpiexec -n K pvbatch partition_and_render.py SCENE.json \\
        --patches DIR/NAME.patches.json --output PREFIX

writes the patches (DIR/NAME.patches.json, NAME.vtpd, the .vti patches)
and PREFIX.png. The image matches the scene rendered whole
(`apvRenderVolume --scene-file SCENE.json`; tested:
ParaView.PartitionAndRender.*). The patch files also open in ParaView
itself (NAME.vtpd).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import apv_paraview  # noqa: E402

ASSIGNMENTS = {"paper": "Paper", "contiguous": "Contiguous", "round-robin": "Round robin",
               "lpt": "Longest processing time"}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", help="the scene file (JSON)")
    parser.add_argument("--patches", required=True, help="the patch index to write and read")
    parser.add_argument("--output", required=True, help="PREFIX of PREFIX.png")
    parser.add_argument("--patch-size", type=int, default=32)
    parser.add_argument("--assignment", choices=sorted(ASSIGNMENTS), default="paper")
    parser.add_argument("--cost", choices=["entropy", "samples"], default="entropy")
    parser.add_argument("--plugin", default=None)
    apv_paraview.add_representation_options(parser)
    args = parser.parse_args()

    apv_paraview.load_plugin(args.plugin)
    import paraview.simple as pvs
    from paraview import servermanager
    scene = apv_paraview.read_scene(args.scene)
    volume = pvs.VolumeSceneReader(FileName=os.path.abspath(args.scene))
    volume.UpdatePipeline()
    arrays = volume.PointData.keys()
    if not arrays:
        raise SystemExit("the volume of '%s' could not be read (see the error above)"
                         % args.scene)
    partitioner = pvs.EntropyPartitioner(Input=volume)
    partitioner.Scalars = ["POINTS", arrays[0]]
    partitioner.PatchSize = args.patch_size
    partitioner.AssignmentMethod = ASSIGNMENTS[args.assignment]
    partitioner.CostEstimate = "Entropy" if args.cost == "entropy" else "Adaptive samples"
    partitioner.MeasureAdaptiveSamples = 1
    folder = os.path.dirname(os.path.abspath(args.patches))
    if not os.path.isdir(folder):
        raise SystemExit("cannot write '%s': the folder '%s' does not exist"
                         % (args.patches, folder))
    # An index left by an earlier run stays in place if this write fails
    # (the writer is atomic): a new write is recognised by its new time.
    before = os.stat(args.patches).st_mtime_ns if os.path.isfile(args.patches) else None
    writer = servermanager.writers.EntropyPatchWriter(Input=partitioner,
                                                      FileName=os.path.abspath(args.patches))
    writer.UpdatePipeline()
    after = os.stat(args.patches).st_mtime_ns if os.path.isfile(args.patches) else None
    if after is None or after == before:
        raise SystemExit("the patches were not written to '%s' (see the error above)"
                         % args.patches)
    pvs.Delete(writer)

    patches = pvs.EntropyPatchReader(FileName=os.path.abspath(args.patches))
    patches.AssignmentMethod = ASSIGNMENTS[args.assignment]
    patches.CostEstimate = "Entropy" if args.cost == "entropy" else "Adaptive samples"
    patches.UpdatePipeline()
    info = patches.GetDataInformation()
    view = pvs.CreateView("RenderView")
    size = scene.get("image_size", [512, 512])
    view.ViewSize = [int(size[0]), int(size[1])]
    apv_paraview.prepare_view(view, scene.get("background", [0.0, 0.0, 0.0]))
    display = pvs.Show(patches, view)
    display.SetRepresentationType(apv_paraview.REPRESENTATION)
    array = patches.PointData.keys()[0]
    pvs.ColorBy(display, ("POINTS", array))
    apv_paraview.apply_transfer_function(display, array, scene["transfer_function"])
    apv_paraview.apply_camera(view, scene["camera"])
    pvs._DisableFirstRenderCameraReset()
    apv_paraview.apply_representation_options(display, args)
    pvs.Render(view)
    apv_paraview.save_screenshot(args.output + ".png", view, view.ViewSize)
    print("processes: %d" % apv_paraview.process_count())
    print("patches: %d" % info.GetNumberOfDataSets())
    print("patch-index: %s" % args.patches)
    print("png: %s.png" % args.output)


if __name__ == "__main__":
    main()
