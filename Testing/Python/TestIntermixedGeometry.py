"""Opaque geometry beside the volume in ParaView (ParaView.IntermixedGeometry):
a box through the engine's volume stops the rays at its depth. The mapper
reads the depth buffer of ParaView's render view, the volume's image is
that of the volume alone wherever the box is not drawn, and where it is the
volume behind the box is gone (less alpha, somewhere a visible part). A new
colour for the box re-renders the view, and the mapper reuses its image.

Usage: pvbatch TestIntermixedGeometry.py SCENE.json
"""
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "ParaView", "Scripts"))
import apv_paraview  # noqa: E402

apv_paraview.load_plugin()
import paraview.simple as pvs  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

failures = []


def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok:
        failures.append(what)


def volume_rgba(mapper):
    image = vtkImageData()
    if not mapper.GetResultImage(image):
        raise SystemExit("the mapper has no image")
    return vtk_to_numpy(image.GetPointData().GetArray("RGBA")).copy()


reader, view, display = apv_paraview.show_scene(sys.argv[1])
pvs.Render(view)
mapper = apv_paraview.adaptive_mapper(display)  # there after the first render
alone = volume_rgba(mapper)
check(not mapper.GetLastIntermixedGeometry(), "the volume alone reads no depth buffer")

box = pvs.Box(XLength=300, YLength=20, ZLength=20, Center=[127, 127, 64])
box_display = pvs.Show(box, view)
box_display.DiffuseColor = [1.0, 0.0, 0.0]
pvs.Render(view)
with_box = volume_rgba(mapper)
check(mapper.GetLastIntermixedGeometry(), "with the box the depth buffer was read")
check(not mapper.GetLastImageReused(), "the box's arrival made a new image")

# Another representation changes, the volume and the box's depth do not:
# ParaView renders the whole view again, the mapper draws its last image.
box_display.DiffuseColor = [0.0, 0.0, 1.0]
pvs.Render(view)
check(mapper.GetLastImageReused(), "a new colour for the box reuses the volume's image")
check((volume_rgba(mapper) == with_box).all(), "the reused image is the last one")

# Where the box is drawn: the box alone, on black.
display.Visibility = 0
pvs.Render(view)
from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter  # noqa: E402
grab = vtkWindowToImageFilter()
grab.SetInput(view.GetRenderWindow())
grab.SetInputBufferTypeToRGB()
grab.ReadFrontBufferOff()
grab.Update()
box_pixels = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).max(axis=1) > 0
display.Visibility = 1
check(box_pixels.any() and not box_pixels.all(), "the box covers part of the view")

outside = ~box_pixels
beside = abs(with_box[outside] - alone[outside]).max()
print("where the box is not drawn: largest difference to the volume alone %.3g" % beside)
# Measured 3e-8: the box widens ParaView's clipping range, which moves the
# rays' origins on the near plane (float rounding only).
check(beside <= 3e-7, "where the box is not drawn the volume's image is the volume alone's")
lost = alone[box_pixels, 3] - with_box[box_pixels, 3]
print("alpha hidden by the box: largest %.3f, mean %.3f" % (lost.max(), lost.mean()))
check((lost >= 0.0).all(), "the box never adds opacity")
check(lost.max() > 0.2, "the box hides a visible part of the volume")
if failures:
    raise SystemExit("\n".join(failures))
