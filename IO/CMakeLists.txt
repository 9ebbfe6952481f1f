# Scene files (../shared/docs/SCENES.md) for every path that renders one:
# the command line, the tests and the study (SceneFile.h), and ParaView and
# VTK pipelines (vtkVolumeSceneReader). SceneFile.h has free functions only:
# not wrapped.
vtk_module_add_module(AdaptiveVolume::IO
  CLASSES vtkVolumeSceneReader
  SOURCES SceneFile.cxx
  NOWRAP_HEADERS SceneFile.h)
# JSON with nlohmann-json, InVesalius projects with libarchive, zfp streams
# with the zfp library (all found at the top).
# zfp is not linked but loaded at run time with its own symbols first
# (SceneFile.cxx, ZfpLibrary: in ParaView's processes libcfitsio exports
# zfp's bit-stream function names); only its headers are used here.
vtk_module_link(AdaptiveVolume::IO
  PRIVATE
    $<BUILD_INTERFACE:apv_warnings>
    nlohmann_json::nlohmann_json LibArchive::LibArchive ${CMAKE_DL_LIBS})
vtk_module_include(AdaptiveVolume::IO
  PRIVATE $<TARGET_PROPERTY:zfp::zfp,INTERFACE_INCLUDE_DIRECTORIES>)
vtk_module_definitions(AdaptiveVolume::IO
  PRIVATE "APV_ZFP_LIBRARY=\"$<TARGET_FILE:zfp::zfp>\"")
