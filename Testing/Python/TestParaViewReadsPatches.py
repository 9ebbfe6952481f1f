"""Debian's ParaView reads the patches vtkEntropyPatchWriter stores: the
.vtpd collection and a single patch file, each patch with its entropy in its
field data.

Usage: pvbatch TestParaViewReadsPatches.py COLLECTION.vtpd POINTS
(POINTS: the points of every patch together, shared layers counted per
patch, as the writer's test wrote them.)
"""
import glob
import os
import sys

import paraview.simple as pvs

collection, expected_points = sys.argv[1], int(sys.argv[2])
reader = pvs.OpenDataFile(collection)
if reader is None:
    raise SystemExit(f"ParaView has no reader for {collection}")
reader.UpdatePipeline()
info = reader.GetDataInformation()
points = info.GetNumberOfPoints()
if points != expected_points:
    raise SystemExit(f"{collection}: {points} points, expected {expected_points}")
if "PatchEntropy" not in reader.FieldData.keys():
    raise SystemExit(f"{collection}: no PatchEntropy field data, only {reader.FieldData.keys()}")
entropy = reader.FieldData["PatchEntropy"].GetRange()
if not (0.0 <= entropy[0] <= entropy[1] <= 8.0):
    raise SystemExit(f"entropies outside [0, 8] bits: {entropy}")

patch = sorted(glob.glob(os.path.join(os.path.dirname(collection), "*_p00000.vti")))[0]
single = pvs.OpenDataFile(patch)
single.UpdatePipeline()
if single.GetDataInformation().GetNumberOfPoints() <= 0 or "density" not in single.PointData.keys():
    raise SystemExit(f"{patch}: no density points")
print(f"ParaView read {collection} ({points} points, entropies {entropy}) and {patch}")
