# The VTK adapter: data and pipeline information in, the apv core does the
# numerics. The core itself is built by Rendering/Core (apv_rendering_core).
set(classes
  vtkAdaptivePreintegratedVolumeMapper
  vtkPremultipliedImageDisplay)

vtk_module_add_module(AdaptiveVolume::Rendering
  CLASSES ${classes}
  SOURCES OpenEXRImageWriter.cxx AtomicFile.cxx
  HEADERS AtomicFile.h
  PRIVATE_HEADERS OpenEXRImageWriter.h)
# BUILD_INTERFACE keeps the static core out of any export set: it is linked
# into this shared library and never installed on its own.
vtk_module_link(AdaptiveVolume::Rendering
  PRIVATE
    $<BUILD_INTERFACE:apv_rendering_core>
    $<BUILD_INTERFACE:apv_warnings>
    OpenEXR::OpenEXR)
