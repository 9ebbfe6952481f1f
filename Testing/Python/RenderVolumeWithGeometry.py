"""Scattered patches (the entropy partitioner's, read back from their
files) rendered with the Adaptive Preintegrated Volume representation next
to an opaque box, the case where ParaView's ordered compositing of the
other representations must not cut through the volume's image: on K
processes the image must equal the one-process image, and on both the
volume's rays stop at the box per pixel (ParaView.VolumeWithGeometry.*).

Usage: [mpiexec -n K] pvbatch RenderVolumeWithGeometry.py SCENE.json PATCH_INDEX OUTPUT.png
"""
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "ParaView", "Scripts"))
import apv_paraview  # noqa: E402

scene_path, index, output = sys.argv[1:4]
apv_paraview.load_plugin()
import paraview.simple as pvs  # noqa: E402

scene = apv_paraview.read_scene(scene_path)
patches = pvs.EntropyPatchReader(FileName=index)
patches.UpdatePipeline()
view = pvs.CreateView("RenderView")
view.ViewSize = [256, 256]
apv_paraview.prepare_view(view, [0.0, 0.0, 0.0])
volume = pvs.Show(patches, view)
volume.SetRepresentationType(apv_paraview.REPRESENTATION)
array = patches.PointData.keys()[0]
pvs.ColorBy(volume, ("POINTS", array))
apv_paraview.apply_transfer_function(volume, array, scene["transfer_function"])
bar = pvs.Show(pvs.Box(XLength=300, YLength=20, ZLength=20, Center=[127, 127, 64]), view)
bar.DiffuseColor = [1.0, 0.0, 0.0]
apv_paraview.apply_camera(view, scene["camera"])
pvs._DisableFirstRenderCameraReset()
pvs.Render(view)
apv_paraview.save_screenshot(output, view, view.ViewSize)
print("processes: %d" % apv_paraview.process_count())
# The rays stop at the box per pixel, on one process as on several (the
# distributed frame reduces every process's depth buffer).
if not apv_paraview.adaptive_mapper(volume).GetLastIntermixedGeometry():
    raise SystemExit("the volume's rays did not stop at the box")
print("intermixed-geometry: 1")
