"""The representation's options and its interaction mode, in pvpython:
- every advanced property reaches the mapper (set, then read back from the
  vtkAdaptivePreintegratedVolumeMapper behind the display);
- an LOD render (the view's InteractiveRender, with the LOD threshold at 0
  so that any data count as large) samples uniformly every
  InteractiveSampleDistance voxels, and the still render after it restores
  the chosen sampling and gives the same image as before the interaction;
- with InteractiveSampling off, LOD renders keep the chosen sampling;
- the representation passes the mapper's progress events on, and
  ParaView's progress handler (which the GUI's progress bar follows) hears
  them during a render.

Usage: pvpython TestRepresentationOptions.py SCENE.json SMALLEST_SPACING
(a scene with non-unit, anisotropic spacing, so that the interactive
distance is seen to be in smallest voxel edges: the skull CT, 0.95703125 x
0.95703125 x 1.5 mm.)
"""
import os
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "ParaView", "Scripts"))
import apv_paraview  # noqa: E402

apv_paraview.load_plugin()
import paraview.simple as pvs  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonCore import vtkCommand  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


reader, view, display = apv_paraview.show_scene(sys.argv[1])
view.ViewSize = [200, 200]
pvs.Render(view)
mapper = apv_paraview.adaptive_mapper(display)

# Options, as ParaView's panel sets them.
settings = {
    "ToleranceError": ("GetToleranceError", 3e-4),
    "ToleranceDepth": ("GetToleranceDepth", 3.0),
    "ToleranceNumber": ("GetToleranceNumber", 5),
    "ToleranceRange": ("GetToleranceRange", 0.03),
    "TransferFunctionSize": ("GetTransferFunctionSize", 128),
    "DepthSlices": ("GetDepthSlices", 32),
    "VolumePatchSize": ("GetPatchSize", 16),
    "EarlyTerminationOpacity": ("GetEarlyTerminationOpacity", 0.99),
    "VolumeNumberOfThreads": ("GetNumberOfThreads", 2),
    "SampleDistance": ("GetSampleDistance", 0.7),
}
for name, (getter, value) in settings.items():
    setattr(display, name, value)
enumerations = {
    "MergeCriterion": ("GetMergeCriterion", "Paper (depth, count, value range)", 0),
    "QuantizationMode": ("GetQuantizationMode", "Paper", 0),
    "PreintegrationMode": ("GetPreintegrationMode", "Paper", 0),
    "CompositingMethod": ("GetCompositingMethod", "Post-classification", 1),
    "DistributedCompositing": ("GetDistributedCompositing", "Ordered packages", 1),
    "PackageMode": ("GetPackageMode", "Fragments", 1),
    "SamplingMethod": ("GetSamplingMethod", "Uniform", 1),
}
for name, (getter, text, value) in enumerations.items():
    setattr(display, name, text)
display.FractionalLookup = 0
display.MergeTransparentIntervals = 0
pvs.Render(view)
for name, (getter, value) in settings.items():
    got = getattr(mapper, getter)()
    check(abs(got - value) < 1e-12, "%s: the mapper has %s, not %s" % (name, got, value))
for name, (getter, text, value) in enumerations.items():
    got = getattr(mapper, getter)()
    check(got == value, "%s '%s': the mapper has %s, not %s" % (name, text, got, value))
check(not mapper.GetFractionalLookup(), "FractionalLookup off did not reach the mapper")
check(not mapper.GetMergeTransparentIntervals(),
      "MergeTransparentIntervals off did not reach the mapper")

# Back to the defaults, then the interaction.
for name in list(settings) + list(enumerations) + ["FractionalLookup",
                                                   "MergeTransparentIntervals"]:
    display.GetProperty(name).SMProperty.ResetToDefault()
display.UpdateVTKObjects()
view.LODThreshold = 0.0


def image():
    result = vtkImageData()
    check(mapper.GetResultImage(result), "no image rendered")
    return vtk_to_numpy(result.GetPointData().GetArray("RGBA")).copy()


pvs.Render(view)
check(mapper.GetSamplingMethod() == 0, "the default sampling is not adaptive")
still = image()
still_samples = mapper.GetLastNumberOfSamples()
view.InteractiveRender()
spacing = float(sys.argv[2])
check(mapper.GetSamplingMethod() == 1 and abs(mapper.GetSampleDistance() - 2.0 * spacing) < 1e-6,
      "an LOD render samples with method %d every %g, not uniformly every 2 voxels of %g"
      % (mapper.GetSamplingMethod(), mapper.GetSampleDistance(), spacing))
interactive_samples = mapper.GetLastNumberOfSamples()
check(interactive_samples < still_samples,
      "the interactive render took %d samples, the still one %d"
      % (interactive_samples, still_samples))
pvs.Render(view)
check(mapper.GetSamplingMethod() == 0 and mapper.GetSampleDistance() == 0.0,
      "the still render after the interaction did not restore the chosen sampling")
check(abs(image() - still).max() == 0.0, "the still render after an interaction differs")
display.InteractiveSampleDistance = 3.0
view.InteractiveRender()
check(abs(mapper.GetSampleDistance() - 3.0 * spacing) < 1e-6,
      "InteractiveSampleDistance 3: the LOD render samples every %g, not %g"
      % (mapper.GetSampleDistance(), 3.0 * spacing))
display.InteractiveSampling = 0
view.InteractiveRender()
check(mapper.GetSamplingMethod() == 0 and mapper.GetLastNumberOfSamples() == still_samples,
      "with InteractiveSampling off an LOD render changed the sampling")

# The mapper's progress, passed on by the representation: the events of a
# render (the mapper's own 0 and 1; no pipeline executes then).
progress = []
representation = display.GetClientSideObject().GetActiveRepresentation()
representation.AddObserver(vtkCommand.ProgressEvent,
                           lambda caller, event: progress.append(caller.GetProgress()))
display.ScalarOpacityUnitDistance = 1.5  # a new table and a new frame
pvs.Render(view)
check(progress[:1] == [0.0] and progress[-1:] == [1.0],
      "the representation's progress during a render went %s, not from 0 to 1" % progress)

# ParaView's progress handler, which the GUI's progress bar follows, hears
# the representation during a render (it drops events closer than its
# interval to the previous one, so the first of a render is the one sure
# to arrive). Only the camera moves: no pipeline executes, so what is heard
# is the mapper's frame.
from paraview import servermanager  # noqa: E402

handler = servermanager.ActiveConnection.Session.GetProgressHandler()
heard = []
handler.AddObserver(vtkCommand.ProgressEvent,
                    lambda caller, event: heard.append(caller.GetLastProgressText()))
time.sleep(1.5)  # past the handler's interval since the last event
view.CameraPosition = [p + 10.0 for p in view.CameraPosition]
pvs.Render(view)
# The bar shows the stage the representation names: a camera move casts
# rays and builds no table.
check("Adaptive Preintegrated Volume: casting rays" in heard
      and not any("table" in text for text in heard),
      "ParaView's progress handler heard %s during a render, not the representation's "
      "ray casting" % heard)

# Lighting through ParaView's own volume properties (Shade, Specular...):
# the mapper lights the volume with the view's lights and counts its
# gradients; unshaded it computes none.
check(mapper.GetLastNumberOfGradientEvaluations() == 0,
      "an unshaded render evaluated %d gradients" % mapper.GetLastNumberOfGradientEvaluations())
unlit = image()
display.Shade = 1
display.Specular = 0.5
pvs.Render(view)
lit = image()
gradients = mapper.GetLastNumberOfGradientEvaluations()
check(0 < gradients <= mapper.GetLastNumberOfSamples(),
      "a shaded render evaluated %d gradients for %d samples"
      % (gradients, mapper.GetLastNumberOfSamples()))
check(abs(lit - unlit).max() > 0.05, "Shade on did not change the image")
display.Shade = 0
pvs.Render(view)
check(abs(image() - unlit).max() == 0.0 and mapper.GetLastNumberOfGradientEvaluations() == 0,
      "Shade off again did not give the unshaded image back")

print("still samples %d, interactive samples %d" % (still_samples, interactive_samples))
if failures:
    raise SystemExit("\n".join(failures))
