# The VTK-free numerical core of the renderer: plain C++17, namespace apv.
# Nothing here may include a VTK header (Testing/Unit checks it).
add_library(apv_rendering_core STATIC
  RayCellCubic.cxx
  ExtremalPoints.cxx
  PatchSampler.cxx
  DepthQuantizer.cxx
  PreintegrationTable.cxx
  Compositor.cxx
)
target_include_directories(apv_rendering_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
set_target_properties(apv_rendering_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(apv_rendering_core PUBLIC Threads::Threads PRIVATE apv_core_warnings)
