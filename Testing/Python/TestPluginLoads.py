"""Loads the plugin in pvbatch (also under mpiexec) and runs its source.

Usage: pvbatch TestPluginLoads.py PLUGIN_LIBRARY
"""
import sys

from paraview.simple import LoadPlugin
import paraview.simple as pvs

plugin = sys.argv[1]
LoadPlugin(plugin, remote=False, ns=globals())

source = MarschnerLobb(Dimensions=[9, 9, 9])  # noqa: F821 (defined by the plugin)
source.UpdatePipeline()
info = source.GetDataInformation()
points = info.GetNumberOfPoints()
value_range = source.PointData["MarschnerLobb"].GetRange()
if points != 9 * 9 * 9:
    raise SystemExit(f"expected 729 points from the plugin's source, got {points}")
if not (0.0 <= value_range[0] < value_range[1] <= 1.0):
    raise SystemExit(f"Marschner-Lobb values out of [0, 1]: {value_range}")
from paraview import servermanager

ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
print(f"plugin {plugin} loaded on {ranks} process(es); source range {value_range}")
