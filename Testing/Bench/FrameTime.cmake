# Frame time of our mapper against vtkFixedPointVolumeRayCastMapper on the
# real CT (same step, image size and threads), in its quick form; figures in
# ${PROJECT_BINARY_DIR}/bench/frame-time.{json,md,png}.
add_test(NAME Bench.FrameTime
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_LIST_DIR}/bench_frame_time.py" --quick --repeat 3 --rounds 1
    --build "${PROJECT_BINARY_DIR}" --scene cranium --file "${APV_CRANIUM_RAW}"
    --out "${PROJECT_BINARY_DIR}/bench" --size 400x400)
set_tests_properties(Bench.FrameTime PROPERTIES LABELS "bench;slow" TIMEOUT 900)

# The accuracy-time study's tools, tests and smoke run.
include("${CMAKE_CURRENT_LIST_DIR}/Study.cmake")
