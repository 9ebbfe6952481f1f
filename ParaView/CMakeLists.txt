# The ParaView face of the mapper: the representation and its prop, the minimum C++
# (the proxies are XML, Plugin/AdaptivePreintegratedVolume.xml). It is
# wrapped for ParaView's client-server streams by the plugin, not for Python.
vtk_module_add_module(AdaptiveVolume::ParaView
  CLASSES vtkAdaptivePreintegratedVolumeRepresentation
  PRIVATE_CLASSES vtkAdaptiveLODVolume)
vtk_module_link(AdaptiveVolume::ParaView PRIVATE $<BUILD_INTERFACE:apv_warnings>)
