set(classes
  vtkMarschnerLobbSource)

vtk_module_add_module(AdaptiveVolume::Filters
  CLASSES ${classes})
vtk_module_link(AdaptiveVolume::Filters PRIVATE $<BUILD_INTERFACE:apv_warnings>)
