# GoogleTest of the VTK-free core (label: unit).
include(GoogleTest)
add_executable(apvCoreTests
  TestRayCellCubic.cxx
  TestExtremalPoints.cxx
  TestPatchSampler.cxx
  TestDepthQuantizer.cxx
  TestPreintegrationTable.cxx
  TestCompositor.cxx
  TestPatchGrid.cxx
  TestRayCaster.cxx
  TestHardCaseRays.cxx
  TestShading.cxx
  TestDistributedFrame.cxx
  TestGhostLayers.cxx
  TestPatchEntropy.cxx
  TestPatchAssignment.cxx
)
target_link_libraries(apvCoreTests PRIVATE apv_rendering_core GTest::gtest_main apv_core_warnings)
gtest_discover_tests(apvCoreTests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Habits checked by the suite.
add_test(NAME Style.CoreHasNoVTKInclude
  COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-core-includes.sh" "${PROJECT_SOURCE_DIR}")
add_test(NAME Style.ClangFormat
  COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-format.sh" "${PROJECT_SOURCE_DIR}")
set_tests_properties(Style.CoreHasNoVTKInclude Style.ClangFormat PROPERTIES LABELS unit TIMEOUT 120)
if(TARGET apv_kernel_x86_64_v3)
  add_test(NAME Style.WideKernelDefinesOnlyItsEntryPoints
    COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-kernel-symbols.sh"
      $<TARGET_OBJECTS:apv_kernel_x86_64_v3>)
  set_tests_properties(Style.WideKernelDefinesOnlyItsEntryPoints PROPERTIES LABELS unit TIMEOUT 60)
endif()
