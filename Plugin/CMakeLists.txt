# The ParaView face of the project: XML plus the modules. Added by
# paraview_plugin_build from the top-level CMakeLists.txt. REQUIRED_ON_SERVER:
# the representation and the filters run where the data are, so a client
# that loads the plugin has pvserver load it too.
paraview_add_plugin(AdaptivePreintegratedVolume
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES
    AdaptiveVolume::Rendering
    AdaptiveVolume::Filters
    AdaptiveVolume::IO
    AdaptiveVolume::ParaView
  MODULE_FILES
    "${PROJECT_SOURCE_DIR}/Rendering/vtk.module"
    "${PROJECT_SOURCE_DIR}/Filters/vtk.module"
    "${PROJECT_SOURCE_DIR}/IO/vtk.module"
    "${PROJECT_SOURCE_DIR}/ParaView/vtk.module"
  SERVER_MANAGER_XML
    AdaptivePreintegratedVolume.xml)
