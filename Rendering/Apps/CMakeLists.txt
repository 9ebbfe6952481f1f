# Scenes shared by the command-line renderer, the regression tests and the
# benchmarks, and the renderer itself (README command 1). Scene files are
# the IO module's (IO/SceneFile.h).
add_library(apvScenes STATIC Scenes.cxx)
target_include_directories(apvScenes PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(apvScenes
  PUBLIC AdaptiveVolume::IO VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore
    VTK::RenderingVolume
  PRIVATE AdaptiveVolume::Filters VTK::IOLegacy VTK::IOImage VTK::ImagingCore
    VTK::CommonExecutionModel apv_warnings)

add_executable(apvRenderVolume apvRenderVolume.cxx)
# The distributed frame's summary is a private header of the module.
target_include_directories(apvRenderVolume PRIVATE
  "${PROJECT_SOURCE_DIR}/Rendering" "${PROJECT_SOURCE_DIR}/Rendering/Core")
target_link_libraries(apvRenderVolume PRIVATE apvScenes
  AdaptiveVolume::Rendering AdaptiveVolume::Filters VTK::ParallelMPI VTK::ParallelCore VTK::ImagingCore
  VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::IOImage
  VTK::InteractionStyle VTK::CommonSystem VTK::CommonCore VTK::FiltersSources apv_warnings)
vtk_module_autoinit(TARGETS apvRenderVolume MODULES
  VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)
