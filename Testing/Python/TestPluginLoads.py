"""Loads the plugin in pvbatch (also under mpiexec) and runs its source.

Usage: pvbatch TestPluginLoads.py PLUGIN_LIBRARY PROCESSES

Checks that pvbatch runs on PROCESSES processes (two independent serial
pvbatch would report 1 each), that every process holds data of the
source (ParaView's data information adds up the processes' points), and
that the plugin's representation is offered for the source's image data.
"""
import sys

from paraview.simple import LoadPlugin
import paraview.simple as pvs

plugin = sys.argv[1]
expected_processes = int(sys.argv[2])
LoadPlugin(plugin, remote=False, ns=globals())

source = MarschnerLobbSignal(Dimensions=[9, 9, 9])  # noqa: F821 (defined by the plugin)
source.UpdatePipeline()
info = source.GetDataInformation()
bounds = info.GetBounds()
value_range = source.PointData["MarschnerLobb"].GetRange()
# Under MPI each rank makes its own piece; the pieces span [-1, 1]^3.
if any(abs(b - e) > 1e-12 for b, e in zip(bounds, [-1, 1] * 3)):
    raise SystemExit(f"expected bounds [-1, 1]^3 from the plugin's source, got {bounds}")
if not (0.0 <= value_range[0] < value_range[1] <= 1.0):
    raise SystemExit(f"Marschner-Lobb values out of [0, 1]: {value_range}")
from paraview import servermanager

ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
if ranks != expected_processes:
    raise SystemExit(f"pvbatch runs on {ranks} process(es), expected {expected_processes}")
# 9 x 9 x 9 points. Pieces of VTK's split share a point layer with their
# neighbours, so K > 1 processes that all hold data hold more than 729.
points = info.GetNumberOfPoints()
if (points == 729) != (ranks == 1) or points < 729:
    raise SystemExit(f"{points} points over {ranks} process(es): some process holds no data")
display = pvs.Show(source)
types = display.GetProperty("Representation").Available
if "Adaptive Preintegrated Volume" not in types:
    raise SystemExit(f"the representation is not offered for image data: {types}")
print(f"plugin {plugin} loaded on {ranks} process(es); {points} points; source range {value_range}")
