# The VTK adapter: data and pipeline information in, the apv core does the
# numerics. The core itself is built by Rendering/Core (apv_rendering_core).
set(classes
  vtkAdaptivePreintegratedVolumeMapper
  vtkPremultipliedCompositer
  vtkPremultipliedImageDisplay)

# The distributed frame's header includes the core's: it is private, for the
# mapper and the build tree's tests.
vtk_module_add_module(AdaptiveVolume::Rendering
  CLASSES ${classes}
  PRIVATE_CLASSES vtkDistributedVolumeFrame
  SOURCES OpenEXRImageWriter.cxx AtomicFile.cxx MPIFrameCommunicator.cxx
  HEADERS AtomicFile.h
  PRIVATE_HEADERS OpenEXRImageWriter.h MPIFrameCommunicator.h)
# BUILD_INTERFACE keeps the static core out of any export set: it is linked
# into this shared library and never installed on its own.
vtk_module_link(AdaptiveVolume::Rendering
  PRIVATE
    $<BUILD_INTERFACE:apv_rendering_core>
    $<BUILD_INTERFACE:apv_warnings>
    OpenEXR::OpenEXR)
