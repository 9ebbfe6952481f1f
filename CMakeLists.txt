cmake_minimum_required(VERSION 3.16)
project(AdaptivePreintegratedVolume VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# APV_CORE_ONLY builds only the VTK-free core and its GoogleTest/benchmarks;
# useful on machines without ParaView and for fast iteration on the numerics.
option(APV_CORE_ONLY "Build only the VTK-free numerical core and its tests" OFF)
option(APV_WARNINGS_AS_ERRORS "Treat warnings in the project's own code as errors" ON)
# APV_SANITIZE: ASAN (AddressSanitizer and UndefinedBehaviorSanitizer) or
# TSAN (ThreadSanitizer); scripts/sanitize.sh builds and runs them.
set(APV_SANITIZE "OFF" CACHE STRING "Sanitizers to build with: OFF, ASAN or TSAN")
set_property(CACHE APV_SANITIZE PROPERTY STRINGS OFF ASAN TSAN)
# Instrumented code runs several times slower (ThreadSanitizer up to ten
# times): the tests' own timeouts scale with it.
if(APV_SANITIZE STREQUAL "TSAN")
  set(APV_TIMEOUT_FACTOR 10)
elseif(APV_SANITIZE STREQUAL "ASAN")
  set(APV_TIMEOUT_FACTOR 5)
else()
  set(APV_TIMEOUT_FACTOR 1)
endif()
# APV_FUZZ: the fuzz targets with libFuzzer (Testing/Fuzz; clang only), the
# project's code instrumented for coverage and built with AddressSanitizer
# and UndefinedBehaviorSanitizer; scripts/fuzz.sh builds and runs them.
option(APV_FUZZ "Build the fuzz targets with libFuzzer (clang)" OFF)
if(APV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APV_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(APV_SANITIZE)
    message(FATAL_ERROR "APV_FUZZ brings its own sanitizers: leave APV_SANITIZE OFF")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for the project's own targets only (not for VTK's headers, which
# come in as SYSTEM includes through their imported targets).
add_library(apv_warnings INTERFACE)
target_compile_options(apv_warnings INTERFACE -Wall -Wextra -Wshadow
  $<$<BOOL:${APV_WARNINGS_AS_ERRORS}>:-Werror>)
# The core is plain C++ and also pedantic-clean; VTK's macros are not
# (vtkTypeMacro leaves an extra ';'), so the VTK classes do without it.
add_library(apv_core_warnings INTERFACE)
target_link_libraries(apv_core_warnings INTERFACE apv_warnings)
target_compile_options(apv_core_warnings INTERFACE -Wpedantic)
if(NOT APV_SANITIZE)
  # OFF (or any false value): no sanitizer.
elseif(APV_SANITIZE STREQUAL "ASAN" OR APV_SANITIZE STREQUAL "ON")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(APV_SANITIZE STREQUAL "TSAN")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
else()
  message(FATAL_ERROR "APV_SANITIZE=${APV_SANITIZE}: use OFF, ASAN or TSAN")
endif()

include(CTest)
enable_testing()
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)

add_subdirectory(Rendering/Core)
add_subdirectory(Testing/Unit)
add_subdirectory(Testing/Bench)

if(APV_CORE_ONLY)
  return()
endif()

# Only the components used, so that ParaView's config looks for the external
# packages of these modules alone (a plain find_package(ParaView) looks for
# those of every module). ParaView: what the plugin links (RemotingCore) and
# the client-server wrapping and XML tools paraview_add_plugin runs. VTK (the
# one bundled with ParaView): the modules our modules, apps and tests use.
find_package(ParaView 5.11 REQUIRED COMPONENTS
  RemotingCore RemotingClientServerStream RemotingViews WrapClientServer ProcessXML)
find_package(VTK 9.2 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonMath CommonSystem
  RenderingCore RenderingVolume RenderingOpenGL2 RenderingVolumeOpenGL2
  InteractionStyle IOImage IOLegacy IOXML IOXMLParser TestingCore TestingRendering
  ParallelCore ParallelMPI mpi RenderingParallel ImagingCore
  Python WrappingPythonCore
  PATHS "${ParaView_DIR}/vtk" NO_DEFAULT_PATH)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(OpenEXR REQUIRED)
# Scene files: JSON, zfp streams, InVesalius projects (Rendering/Apps).
find_package(nlohmann_json 3.10 REQUIRED)
find_package(zfp 1.0 REQUIRED)
find_package(LibArchive REQUIRED)

# The plugin builds the two VTK modules (Rendering/, Filters/) through its
# MODULE_FILES. paraview_plugin_build adds the folder of the scanned
# paraview.plugin as a subdirectory, hence Plugin/paraview.plugin (a link to
# the top-level file) is what is scanned.
include(GNUInstallDirs)
# A ParaView plugin must be a shared library (and so are its modules).
set(BUILD_SHARED_LIBS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
paraview_plugin_scan(
  PLUGIN_FILES "${PROJECT_SOURCE_DIR}/Plugin/paraview.plugin"
  PROVIDES_PLUGINS apv_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)
paraview_plugin_build(
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "paraview-plugins"
  PLUGINS ${apv_plugins})

# Python: the VTK classes of the modules (not the ParaView representation,
# which ParaView reaches through its client-server wrapping), for plain VTK
# pipelines in pvpython and pvbatch:
#   from adaptivevolume.vtkAdaptiveVolumeRendering import vtkAdaptivePreintegratedVolumeMapper
# with <build>/lib/python3/dist-packages on PYTHONPATH (or the installed
# site-packages). The dependencies are ParaView's own vtkmodules.
vtk_module_wrap_python(
  MODULES AdaptiveVolume::Rendering AdaptiveVolume::Filters AdaptiveVolume::IO
  TARGET AdaptiveVolume::PythonModules
  PYTHON_PACKAGE "adaptivevolume"
  MODULE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/adaptivevolume"
  INSTALL_HEADERS OFF
  BUILD_STATIC OFF
  WRAPPED_MODULES apv_python_wrapped_modules)
set(APV_PYTHON_PATH "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
# The package's __init__: the wrapped modules are its submodules.
file(WRITE "${APV_PYTHON_PATH}/adaptivevolume/__init__.py"
  "\"\"\"The adaptive preintegrated volume renderer's VTK classes.\"\"\"\n")
install(FILES "${APV_PYTHON_PATH}/adaptivevolume/__init__.py"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/adaptivevolume")

add_subdirectory(Rendering/Apps)
add_subdirectory(Testing/Render)
add_subdirectory(Testing/Distributed)
add_subdirectory(Testing/Python)
add_subdirectory(Testing/Fuzz)
include(Testing/Bench/FrameTime.cmake)
