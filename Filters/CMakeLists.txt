set(classes
  vtkEntropyPartitioner
  vtkEntropyPatchReader
  vtkEntropyPatchWriter
  vtkMarschnerLobbSource)

vtk_module_add_module(AdaptiveVolume::Filters
  CLASSES ${classes}
  SOURCES PatchMetadata.cxx PatchIndex.cxx
  PRIVATE_HEADERS PatchMetadata.h PatchIndex.h)
# The entropy and the assignment are the VTK-free core's (static, linked
# in; BUILD_INTERFACE keeps it out of any export set).
vtk_module_link(AdaptiveVolume::Filters
  PRIVATE
    $<BUILD_INTERFACE:apv_rendering_core>
    $<BUILD_INTERFACE:apv_warnings>
    nlohmann_json::nlohmann_json)
