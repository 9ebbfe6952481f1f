# The accuracy-time study (README "Accuracy–time study"): the converged
# reference renderer apvReference, independent of the numerical core (it
# links apvScenes and VTK, never apv_rendering_core or the mapper), the
# image comparison apvCompareImages, and their tests. Included from
# FrameTime.cmake, after VTK, OpenEXR and apvScenes.
include(GoogleTest)
set(apv_study_dir "${CMAKE_CURRENT_LIST_DIR}")
add_library(apvStudyTools STATIC
  "${apv_study_dir}/ReferenceRenderer.cxx"
  "${apv_study_dir}/ImageFiles.cxx"
  "${apv_study_dir}/ImageCompare.cxx")
target_include_directories(apvStudyTools PUBLIC "${apv_study_dir}")
target_link_libraries(apvStudyTools
  PUBLIC apvScenes VTK::CommonCore VTK::CommonDataModel VTK::CommonMath VTK::RenderingCore
    VTK::IOImage OpenEXR::OpenEXR Threads::Threads AdaptiveVolume::Rendering
  PRIVATE apv_warnings)

add_executable(apvReference "${apv_study_dir}/apvReference.cxx")
target_link_libraries(apvReference PRIVATE apvStudyTools nlohmann_json::nlohmann_json apv_warnings)
add_executable(apvCompareImages "${apv_study_dir}/apvCompareImages.cxx")
target_link_libraries(apvCompareImages PRIVATE apvStudyTools apv_warnings)

# Closed forms and convergence of the reference, the image files and error
# figures (label: unit; no X display needed, a few seconds).
add_executable(apvStudyToolTests
  "${apv_study_dir}/TestReferenceRenderer.cxx"
  "${apv_study_dir}/TestCompareImages.cxx")
target_link_libraries(apvStudyToolTests PRIVATE apvStudyTools GTest::gtest_main apv_warnings)
math(EXPR apv_study_timeout "60 * ${APV_TIMEOUT_FACTOR}") # sanitizers run slower
gtest_discover_tests(apvStudyToolTests TEST_PREFIX "Study." PROPERTIES LABELS unit TIMEOUT ${apv_study_timeout}
  DISCOVERY_TIMEOUT 60)

# The two tools from the command line on a tiny scene (label: bench).
add_test(NAME Bench.StudyTools
  COMMAND bash "${apv_study_dir}/test-study-tools.sh" $<TARGET_FILE:apvReference>
    $<TARGET_FILE:apvCompareImages> "${PROJECT_BINARY_DIR}/Testing/Temporary")
set_tests_properties(Bench.StudyTools PROPERTIES LABELS bench TIMEOUT 60)

# The accuracy-time study's smoke run (README "Accuracy–time study"): one
# small scene (marschner_lobb at 128x128), a handful of configurations, one
# round of one frame, a coarse reference; the script checks that its CSV,
# Markdown and plot were written and that the PSNRs are finite and ordered
# (uniform at 1/4 voxel beats 2 voxels). It renders, so it needs an X
# display (scripts/test.sh provides one; alone, the script starts xvfb-run).
add_test(NAME Bench.StudySmoke
  COMMAND /usr/bin/python3 "${apv_study_dir}/study.py" --quick --threads 2
    --build "${PROJECT_BINARY_DIR}" --out "${PROJECT_BINARY_DIR}/bench/study-smoke")
set_tests_properties(Bench.StudySmoke PROPERTIES LABELS bench TIMEOUT 300)
