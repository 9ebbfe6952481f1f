"""Loads the plugin in pvbatch (also under mpiexec) and runs its source.

Usage: pvbatch TestPluginLoads.py PLUGIN_LIBRARY
"""
import sys

from paraview.simple import LoadPlugin
import paraview.simple as pvs

plugin = sys.argv[1]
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
print(f"plugin {plugin} loaded on {ranks} process(es); source range {value_range}")
