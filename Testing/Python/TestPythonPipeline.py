"""A plain VTK pipeline in pvpython or pvbatch through the Python wrapping:

    from adaptivevolume.vtkAdaptiveVolumeRendering import vtkAdaptivePreintegratedVolumeMapper
    from adaptivevolume.vtkAdaptiveVolumeFilters import vtkEntropyPartitioner

Marschner-Lobb source -> vtkEntropyPartitioner -> the mapper in a
vtkRenderWindow. Under `mpiexec -n K pvbatch --symmetric` every process
runs it: the partitioner balances the patches over the processes and the
mapper renders them together. Checked on process 0:
- the image matches a one-process render of the whole signal (a second
  mapper with no controller, vtkImageData input): patch faces are sample
  points of a partitioned volume and not of the whole one, so the two
  differ by the sampler's error at the faces; measured max 1.14e-4 and rms
  7.9e-6 on 1, 2 and 3 processes, asserted at most 3.5e-4 and 2.5e-5;
- the partitioner's metadata cover every patch, with owners in [0, K);
- the partitioner reported its phases (a progress between 0 and 1) and the
  mapper its frame (0, then 1);
- vtkVolumeSceneReader gives each process its z slab of VTK's split, as the
  command line cuts the volume.

Usage: pvpython|pvbatch [--symmetric] TestPythonPipeline.py PYTHON_PATH PROCESSES SCENE.json
"""
import sys

sys.path.insert(0, sys.argv[1])
expected_processes = int(sys.argv[2])

from adaptivevolume.vtkAdaptiveVolumeFilters import (  # noqa: E402
    vtkEntropyPartitioner, vtkMarschnerLobbSource)
from adaptivevolume.vtkAdaptiveVolumeIO import vtkVolumeSceneReader  # noqa: E402
from adaptivevolume.vtkAdaptiveVolumeRendering import (  # noqa: E402
    vtkAdaptivePreintegratedVolumeMapper)
from vtkmodules.vtkCommonCore import vtkCommand  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction  # noqa: E402
from vtkmodules.vtkParallelCore import vtkMultiProcessController  # noqa: E402
from vtkmodules.vtkRenderingCore import (  # noqa: E402
    vtkColorTransferFunction, vtkRenderWindow, vtkRenderer, vtkVolume, vtkVolumeProperty)
import vtkmodules.vtkRenderingOpenGL2  # noqa: E402,F401 (the render window's backend)
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

controller = vtkMultiProcessController.GetGlobalController()
processes = controller.GetNumberOfProcesses() if controller else 1
rank = controller.GetLocalProcessId() if controller else 0
if processes != expected_processes:
    raise SystemExit("expected %d processes, the global controller has %d"
                     % (expected_processes, processes))


def watch(algorithm):
    values = []
    algorithm.AddObserver(vtkCommand.ProgressEvent,
                          lambda caller, event: values.append(caller.GetProgress()))
    return values


def volume_property():
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(0.0, 0.0)
    opacity.AddPoint(0.5, 0.05)
    opacity.AddPoint(1.0, 0.3)
    color = vtkColorTransferFunction()
    color.AddRGBPoint(0.0, 0.2, 0.3, 1.0)
    color.AddRGBPoint(1.0, 1.0, 0.8, 0.2)
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(color)
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(0.05)
    return prop


def render(mapper):
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volume_property())
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    renderer.ResetCamera()
    renderer.GetActiveCamera().Azimuth(30)
    renderer.GetActiveCamera().Elevation(20)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(160, 120)
    window.AddRenderer(renderer)
    window.Render()
    image = vtkImageData()
    return image if mapper.GetResultImage(image) else None


source = vtkMarschnerLobbSource()
source.SetDimensions(41, 41, 41)
partitioner = vtkEntropyPartitioner()
partitioner.SetInputConnection(source.GetOutputPort())
partitioner.SetPatchSize(10)
partitioner_progress = watch(partitioner)
mapper = vtkAdaptivePreintegratedVolumeMapper()
mapper.SetInputConnection(partitioner.GetOutputPort())
mapper.SetNumberOfThreads(1)
mapper_progress = watch(mapper)
distributed = render(mapper)

# Each process's piece of a scene's volume (the engine, 256 x 256 x 128):
# a z slab, x and y whole.
reader = vtkVolumeSceneReader()
reader.SetFileName(sys.argv[3])
reader.UpdatePiece(rank, processes, 0)
piece = reader.GetOutput().GetExtent()
slab = 127 // processes  # cells per slab, the last takes the rest
first = rank * slab
last = 127 if rank == processes - 1 else (rank + 1) * slab
piece_error = None
if tuple(piece) != (0, 255, 0, 255, first, last):
    piece_error = "process %d read the extent %s, not the z slab %s" % (
        rank, piece, (0, 255, 0, 255, first, last))
if controller and processes > 1:
    from vtkmodules.vtkCommonCore import vtkIntArray
    mine = vtkIntArray()
    mine.InsertNextValue(0 if piece_error is None else 1)
    everyone = vtkIntArray()
    controller.Gather(mine, everyone, 0)
    bad_pieces = [i for i in range(everyone.GetNumberOfTuples()) if everyone.GetValue(i)]
else:
    bad_pieces = [] if piece_error is None else [0]

if rank == 0:
    failures = []
    if bad_pieces:
        failures.append("processes %s did not read their z slab (process 0: %s)"
                        % (bad_pieces, piece_error))
    fields = partitioner.GetOutput().GetFieldData()
    patches = fields.GetArray("PatchOwner")
    extents = fields.GetArray("PatchExtent")
    if patches is None or extents is None:
        failures.append("the partitioner's output has no PatchOwner / PatchExtent field data")
    else:
        # 10-cell bricks of the 40^3 cells, cut again where a piece boundary
        # runs through one (3 processes): the patches tile the cells.
        owners = vtk_to_numpy(patches)
        e = vtk_to_numpy(extents).reshape(-1, 6)
        cells = int(((e[:, 1] - e[:, 0]) * (e[:, 3] - e[:, 2]) * (e[:, 5] - e[:, 4])).sum())
        if len(owners) < 64 or cells != 40 ** 3:
            failures.append("%d patches holding %d cells; expected at least 64 holding 40^3"
                            % (len(owners), cells))
        if owners.min() < 0 or owners.max() >= processes:
            failures.append("patch owners outside [0, %d): %s" % (processes, sorted(set(owners))))
    if not any(0.0 < p < 1.0 for p in partitioner_progress):
        failures.append("the partitioner reported no phase: progress %s" % partitioner_progress)
    if mapper_progress[:1] != [0.0] or mapper_progress[-1:] != [1.0]:
        failures.append("the mapper's progress went %s, not from 0 to 1" % mapper_progress)

    # The same signal rendered by one process alone.
    whole = vtkMarschnerLobbSource()
    whole.SetDimensions(41, 41, 41)
    whole.Update()
    serial_mapper = vtkAdaptivePreintegratedVolumeMapper()
    serial_mapper.SetController(None)
    serial_mapper.SetInputData(whole.GetOutput())
    serial_mapper.SetNumberOfThreads(1)
    serial = render(serial_mapper)
    if distributed is None or serial is None:
        failures.append("no image: distributed %s, serial %s" % (distributed, serial))
    else:
        a = vtk_to_numpy(distributed.GetPointData().GetArray("RGBA"))
        b = vtk_to_numpy(serial.GetPointData().GetArray("RGBA"))
        difference = abs(a - b).max()
        rms = float(((a - b) ** 2).mean()) ** 0.5
        if b[:, 3].max() < 0.1:
            failures.append("the serial image is nearly empty (largest alpha %g)" % b[:, 3].max())
        if difference > 3.5e-4 or rms > 2.5e-5:
            failures.append("distributed and serial images differ by up to %g (rms %g; bounds "
                            "3.5e-4 and 2.5e-5)" % (difference, rms))
        print("processes %d, patches %d, largest difference %.3g, rms %.3g, samples %d"
              % (processes, patches.GetNumberOfTuples(), difference, rms,
                 mapper.GetLastNumberOfSamples()))
    if failures:
        raise SystemExit("\n".join(failures))
