# VTK-style tests of the mapper (label: render): regression images against
# baselines in Data/Baseline, the comparison with VTK's fixed-point ray
# caster, the OpenEXR round trip and bad input. They need an X display; the
# test command (scripts/test.sh) provides one with xvfb-run.

# Test timeouts: 300 s, times the sanitizers' slow-down (APV_TIMEOUT_FACTOR).
math(EXPR apv_test_timeout "300 * ${APV_TIMEOUT_FACTOR}")
set(APV_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
  "The shared real datasets (open-scivis/, vtk-classic/)")
set(APV_BASELINES "${PROJECT_SOURCE_DIR}/Data/Baseline")
set(temporary "${CMAKE_CURRENT_BINARY_DIR}/Temporary")
file(MAKE_DIRECTORY "${temporary}")

# The default scene's CT ships in Debian's invesalius-examples as a tar.gz;
# its raw volume is extracted into the build tree.
set(APV_CRANIUM_ARCHIVE "/usr/share/doc/invesalius-examples/examples/Cranium.inv3" CACHE FILEPATH
  "InVesalius example project holding the default scene's CT")
set(APV_CRANIUM_RAW "${PROJECT_BINARY_DIR}/Data/cranium-int16-256x256x108.raw")
if(NOT EXISTS "${APV_CRANIUM_RAW}")
  if(NOT EXISTS "${APV_CRANIUM_ARCHIVE}")
    message(FATAL_ERROR "${APV_CRANIUM_ARCHIVE} is missing: run scripts/setup.sh (invesalius-examples)")
  endif()
  file(ARCHIVE_EXTRACT INPUT "${APV_CRANIUM_ARCHIVE}" DESTINATION "${PROJECT_BINARY_DIR}/Data/inv3"
    PATTERNS "*/matrix.dat")
  file(GLOB_RECURSE matrix "${PROJECT_BINARY_DIR}/Data/inv3/*matrix.dat")
  file(RENAME "${matrix}" "${APV_CRANIUM_RAW}")
endif()
set(APV_CRANIUM_RAW "${APV_CRANIUM_RAW}" PARENT_SCOPE)

set(image_tests
  TestAdaptiveVolumeMapperMarschnerLobb
  TestAdaptiveVolumeMapperIronProtein
  TestAdaptiveVolumeMapperCranium
  TestAdaptiveVolumeMapperCameraInside)
set(other_tests
  TestAdaptiveVolumeMapperVersusFixedPoint
  TestAdaptiveVolumeMapperAdaptiveVersusUniform
  TestAdaptiveVolumeMapperOpenEXR
  TestAdaptiveVolumeMapperDisplay
  TestAdaptiveVolumeMapperBadInput
  TestAdaptiveVolumeMapperTableRebuild
  TestAdaptiveVolumeMapperProgress
  TestAdaptiveVolumeMapperIntermixedGeometry
  TestAdaptiveVolumeMapperImageReuse
  TestAdaptiveVolumeMapperShading
  TestAdaptiveVolumeMapperHardCases
  TestAdaptiveVolumeMapperInvariance
  TestAdaptiveVolumeMapperGeometry
  TestSceneFile
  TestPatchMetadataWrites)

set(sources)
foreach(test IN LISTS image_tests other_tests)
  list(APPEND sources ${test}.cxx)
endforeach()
create_test_sourcelist(driver apvRenderTests.cxx ${sources})
add_executable(apvRenderTests ${driver})
target_link_libraries(apvRenderTests PRIVATE apvScenes AdaptiveVolume::Rendering AdaptiveVolume::Filters
  VTK::TestingRendering VTK::TestingCore VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2
  VTK::IOImage VTK::IOLegacy VTK::IOXML VTK::InteractionStyle VTK::FiltersSources OpenEXR::OpenEXR
  zfp::zfp apv_warnings)
# TestPatchMetadataWrites calls the patch metadata writers (Filters'
# private PatchIndex.h, which uses the core's patch extent type).
target_include_directories(apvRenderTests PRIVATE "${PROJECT_SOURCE_DIR}/Rendering/Core")
vtk_module_autoinit(TARGETS apvRenderTests MODULES
  VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)

foreach(test IN LISTS image_tests other_tests)
  add_test(NAME Render.${test}
    COMMAND apvRenderTests ${test}
      -D "${APV_SHARED_DATA}" -T "${temporary}" -V "${APV_BASELINES}/${test}.png"
      --cranium "${APV_CRANIUM_RAW}" --scenes "${PROJECT_SOURCE_DIR}/Testing/Scenes")
  set_tests_properties(Render.${test} PROPERTIES LABELS render TIMEOUT ${apv_test_timeout})
endforeach()

# The command-line renderer on a scene file, good and bad.
add_test(NAME Apps.RenderVolumeSceneFile
  COMMAND bash "${PROJECT_SOURCE_DIR}/Testing/Apps/test-render-volume.sh"
    $<TARGET_FILE:apvRenderVolume> "${PROJECT_SOURCE_DIR}/Testing/Scenes" "${temporary}")
set_tests_properties(Apps.RenderVolumeSceneFile PROPERTIES LABELS render TIMEOUT ${apv_test_timeout})

# Nothing lost on a failed write: every file the command line writes, against
# an unwritable folder and a short write (a file-size limit).
add_test(NAME Apps.AtomicWrites
  COMMAND bash "${PROJECT_SOURCE_DIR}/Testing/Apps/test-atomic-writes.sh"
    $<TARGET_FILE:apvRenderVolume> "${temporary}")
set_tests_properties(Apps.AtomicWrites PROPERTIES LABELS render TIMEOUT ${apv_test_timeout})
