# Fuzz targets (issue 12, section 5): the scene-file parser, the patch
# metadata reader, the raw and zfp readers and the sampler's input ranges.
#
# Each target is one LLVMFuzzerTestOneInput. With APV_FUZZ (clang,
# scripts/fuzz.sh) it links libFuzzer, with AddressSanitizer and
# UndefinedBehaviorSanitizer over the project's code; in the regular
# build it links FuzzReplay.cxx instead, and its committed corpus (seeds
# and every input a fuzzer failed on) runs as a test (label fuzz). The
# bounded fuzzing run itself is the test Fuzz.Bounded (label slow).

# Test timeouts: 300 s, times the sanitizers' slow-down (APV_TIMEOUT_FACTOR).
math(EXPR apv_test_timeout "300 * ${APV_TIMEOUT_FACTOR}")
set(APV_FUZZ_CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus")

function(apv_add_fuzz_target name)
  add_executable(apvFuzz${name} Fuzz${name}.cxx)
  if(APV_FUZZ)
    target_link_options(apvFuzz${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(apvFuzz${name} PRIVATE FuzzReplay.cxx)
  endif()
  target_link_libraries(apvFuzz${name} PRIVATE ${ARGN} apv_warnings)
  add_test(NAME Fuzz.${name}.Corpus
    COMMAND apvFuzz${name} "${APV_FUZZ_CORPUS}/${name}")
  set_tests_properties(Fuzz.${name}.Corpus PROPERTIES LABELS fuzz TIMEOUT ${apv_test_timeout})
endfunction()

apv_add_fuzz_target(RaySampler apv_rendering_core)
apv_add_fuzz_target(SceneFile AdaptiveVolume::IO VTK::RenderingCore)
apv_add_fuzz_target(VolumeFile AdaptiveVolume::IO VTK::CommonDataModel)
apv_add_fuzz_target(PatchIndex AdaptiveVolume::Filters VTK::CommonDataModel)
# The committed scenes are valid inputs of the parser too.
add_test(NAME Fuzz.SceneFile.Scenes
  COMMAND apvFuzzSceneFile "${PROJECT_SOURCE_DIR}/Testing/Scenes")
set_tests_properties(Fuzz.SceneFile.Scenes PROPERTIES LABELS fuzz TIMEOUT ${apv_test_timeout})

if(NOT APV_FUZZ)
  # The fuzzers themselves, for a bounded time each, in a clang build of
  # their own (build-fuzz next to the main build; the first run compiles
  # it, a few minutes). Any crash, failed check or hang fails the test and
  # leaves its input in build-fuzz/crashes.
  set(APV_FUZZ_SECONDS 60 CACHE STRING "Seconds Fuzz.Bounded gives each fuzz target")
  add_test(NAME Fuzz.Bounded
    COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/fuzz.sh" "${APV_FUZZ_SECONDS}")
  set_tests_properties(Fuzz.Bounded PROPERTIES LABELS "slow;fuzz" TIMEOUT 2400 RUN_SERIAL TRUE)
endif()
