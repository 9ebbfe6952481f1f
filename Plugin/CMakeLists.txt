# The ParaView face of the project: XML plus the modules. Added by
# paraview_plugin_build from the top-level CMakeLists.txt.
paraview_add_plugin(AdaptivePreintegratedVolume
  VERSION "${PROJECT_VERSION}"
  MODULES
    AdaptiveVolume::Rendering
    AdaptiveVolume::Filters
  MODULE_FILES
    "${PROJECT_SOURCE_DIR}/Rendering/vtk.module"
    "${PROJECT_SOURCE_DIR}/Filters/vtk.module"
  SERVER_MANAGER_XML
    AdaptivePreintegratedVolume.xml)
