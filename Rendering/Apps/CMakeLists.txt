# Scenes shared by the command-line renderer, the regression tests and the
# benchmarks, and the renderer itself (README command 1).
add_library(apvScenes STATIC Scenes.cxx)
target_include_directories(apvScenes PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(apvScenes
  PUBLIC VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore VTK::RenderingVolume
  PRIVATE AdaptiveVolume::Filters VTK::IOLegacy VTK::IOImage apv_warnings)

add_executable(apvRenderVolume apvRenderVolume.cxx)
target_link_libraries(apvRenderVolume PRIVATE apvScenes
  AdaptiveVolume::Rendering VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::IOImage
  VTK::InteractionStyle VTK::CommonSystem VTK::CommonCore apv_warnings)
vtk_module_autoinit(TARGETS apvRenderVolume MODULES
  VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)
