# The VTK-free numerical core of the renderer: plain C++17, namespace apv.
# Nothing here may include a VTK header (Testing/Unit checks it).
add_library(apv_rendering_core STATIC
  RayCellCubic.cxx
  ExtremalPoints.cxx
  PatchSampler.cxx
  DepthQuantizer.cxx
  PreintegrationTable.cxx
  PreintegrationKernel.cxx
  PreintegrationKernelBaseline.cxx
  Compositor.cxx
  RayCaster.cxx
  ImageCaster.cxx
  Shading.cxx
  DistributedFrame.cxx
  GhostLayers.cxx
  ImageCompositing.cxx
  PatchEntropy.cxx
  PatchAssignment.cxx
)
target_include_directories(apv_rendering_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
# Linked into shared libraries (the VTK module, the plugin): without these,
# every call between the core's own functions that the compiler did not
# inline would go through the PLT, and none could be inlined across the
# boundary that interposition leaves open.
set_target_properties(apv_rendering_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(apv_rendering_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-semantic-interposition>)
target_link_libraries(apv_rendering_core PUBLIC Threads::Threads PRIVATE apv_core_warnings)

# A second copy of the preintegration build kernel for x86-64-v3 CPUs (AVX2,
# FMA), chosen at run time; the baseline copy serves every other CPU. The
# file raises the instruction set with a pragma for the kernel only; it is
# an object library so that Testing/Unit can check its object file: an
# inline function emitted there out of line with AVX2 code (a weak symbol)
# could be picked by the linker for the whole library.
include(CheckCXXCompilerFlag)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  check_cxx_compiler_flag("-march=x86-64-v3" APV_COMPILER_HAS_X86_64_V3)
  if(APV_COMPILER_HAS_X86_64_V3)
    add_library(apv_kernel_x86_64_v3 OBJECT PreintegrationKernelX86V3.cxx)
    target_include_directories(apv_kernel_x86_64_v3 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    set_target_properties(apv_kernel_x86_64_v3 PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_link_libraries(apv_kernel_x86_64_v3 PRIVATE apv_core_warnings)
    target_sources(apv_rendering_core PRIVATE $<TARGET_OBJECTS:apv_kernel_x86_64_v3>)
    set_source_files_properties(PreintegrationKernel.cxx PROPERTIES
      COMPILE_DEFINITIONS APV_HAVE_X86_64_V3_KERNEL)
  endif()
endif()
