# Distributed rendering under mpiexec (label: mpi). Every run has a timeout:
# a hang is a bug, and the timeout is how the suite finds it.
add_executable(apvDistributedTest TestDistributedRendering.cxx)
target_include_directories(apvDistributedTest PRIVATE
  "${PROJECT_SOURCE_DIR}/Rendering" "${PROJECT_SOURCE_DIR}/Rendering/Core")
target_link_libraries(apvDistributedTest PRIVATE AdaptiveVolume::Rendering
  VTK::ParallelMPI VTK::ParallelCore VTK::ImagingCore VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::CommonDataModel VTK::FiltersSources apv_warnings)
vtk_module_autoinit(TARGETS apvDistributedTest MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)

find_program(APV_MPIEXEC NAMES mpiexec REQUIRED)
set(mpirun "${APV_MPIEXEC}" --allow-run-as-root --oversubscribe)
# The same image at every process count, for each package mode and sampling
# method: 12 blocks of unequal sizes, dealt round robin (1, 2, 3, 4 and 8
# processes: 12 is not a multiple of 8, so some hold one block, some two).
foreach(np 1 2 3 4 8)
  foreach(package samples fragments)
    foreach(sampling adaptive uniform)
      add_test(NAME MPI.SameImage.np${np}.${package}.${sampling}
        COMMAND ${mpirun} -np ${np} $<TARGET_FILE:apvDistributedTest>
          --package ${package} --sampling ${sampling})
    endforeach()
  endforeach()
endforeach()
# One piece per process from VTK's extent-split pipeline: each is a box, so
# whole images composite through vtkPremultipliedCompositer (the automatic
# choice); the packages path must agree.
foreach(np 2 3 4)
  foreach(compositing auto packages)
    add_test(NAME MPI.Pieces.np${np}.${compositing}
      COMMAND ${mpirun} -np ${np} $<TARGET_FILE:apvDistributedTest> --input pieces --frames 2
        --compositing ${compositing})
  endforeach()
endforeach()
# Images forced where a process's blocks are not one box (2 processes: the
# blocks dealt round robin are scattered): an error everywhere.
add_test(NAME MPI.BadInput.imagesOfScatteredBlocks
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --bad images --compositing images)
# Empty cases: a process without a block (3 blocks on 4 processes), rays
# that miss (most of the image), and a volume made transparent.
add_test(NAME MPI.AProcessWithoutBlocks
  COMMAND ${mpirun} -np 4 $<TARGET_FILE:apvDistributedTest> --blocks 3 --frames 2)
# A narrow view of block 2 alone (3 blocks on 4 processes): the blocks of
# processes 0 and 1 lie outside the view (and process 3 holds none), so a
# culler working from each process's own bounds dropped the volume on 0
# and 1 and the frame hung on the others; the processes agree on the
# bounds, and every process must report the whole volume's.
add_test(NAME MPI.ProcessesOutOfView
  COMMAND ${mpirun} -np 4 $<TARGET_FILE:apvDistributedTest> --blocks 3 --view 2)
# A hole: block 4 of 12 missing, as when a piece was cut for another
# number of processes: it renders, and process 0 warns once.
add_test(NAME MPI.AHoleInTheVolume
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --drop 4 --frames 2)
add_test(NAME MPI.TransparentVolume
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --transparent 1)
# Opaque geometry stops the rays per pixel at the nearest surface of any
# process: a sphere drawn by process 1 alone (process 0's window has none),
# by every process with fragments, and beside pieces (whole images). The
# image must equal the same blocks with the sphere on one process, and
# the whole volume with it (which one process intermixes on its own).
add_test(NAME MPI.OpaqueGeometry.np2.oneProcessDraws
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --geometry 1 --frames 2)
add_test(NAME MPI.OpaqueGeometry.np3.fragments
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --geometry -2 --package fragments)
add_test(NAME MPI.OpaqueGeometry.np2.pieces
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --input pieces --geometry 0)
# Lighting and gradient opacity: each block's gradients read a ghost layer
# of its neighbours' points, exchanged between the processes, so the image
# equals the same blocks shaded on one process, and the whole volume shaded
# by one process (whose central differences run through the faces).
add_test(NAME MPI.Shading.np2.light
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --shade light --frames 2)
add_test(NAME MPI.Shading.np3.gradientOpacity
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --shade gradient-opacity)
add_test(NAME MPI.Shading.np2.pieces
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --input pieces --shade light)
# A block that changes on its process alone: the ghost layers its
# neighbours on the other processes took from it are exchanged again.
add_test(NAME MPI.Shading.np3.blockChanges
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --shade light --frames 2 --change 4)
# Unchanged on every process, a re-render reuses the last image; a change
# on any one process (its data, the root's camera, the geometry, the
# transfer function) casts the frame again. Through packages, shaded, and
# through whole images. The pieces' source re-executes on one process
# alone, which hung there in the bounds' agreement when it was keyed on
# the local input's modification time.
add_test(NAME MPI.ImageReuse.np2
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --reuse 1)
add_test(NAME MPI.ImageReuse.np3.shaded
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --shade light --reuse 1)
add_test(NAME MPI.ImageReuse.np2.pieces
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --input pieces --reuse 1)
add_test(NAME MPI.ImageReuse.np2.geometry
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvDistributedTest> --geometry 1 --reuse 1)
# Every process looks beyond the volume (culled on all), then one process
# alone receives a block in view: the bounds are agreed at the culler's
# first call of every frame, so no process culls it while another waits.
add_test(NAME MPI.BlockArrivesInView.np3
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --arrives 1)
# Bad input on one process is an error on every process, and no hang.
foreach(bad spacing overlap huge grid)
  add_test(NAME MPI.BadInput.${bad}
    COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvDistributedTest> --bad ${bad} --frames 2)
endforeach()
# No hang: 20 consecutive 2-process renders, each under its own timeout
# (the slow variant: 100 under a second job loading both cores).
add_test(NAME MPI.NoHang
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/no-hang.sh" 20 0 ${mpirun} -np 2
    $<TARGET_FILE:apvDistributedTest> --frames 3)
add_test(NAME MPI.NoHangUnderLoad
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/no-hang.sh" 100 1 ${mpirun} -np 2
    $<TARGET_FILE:apvDistributedTest> --frames 3)
# The command line under mpiexec: rank 0 writes the image of the whole
# volume, the same as one process renders, and reports the split.
add_test(NAME MPI.CommandLine
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/test-command-line.sh" "${APV_MPIEXEC}"
    $<TARGET_FILE:apvRenderVolume> $<TARGET_FILE:apvCompareImages>
    "${PROJECT_SOURCE_DIR}/Testing/Scenes" "${CMAKE_CURRENT_BINARY_DIR}/Temporary")
# The benchmark's smoke run: it runs, parses and writes its report.
add_test(NAME MPI.BenchmarkSmoke
  COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/Testing/Bench/bench_distributed.py"
    --build "${PROJECT_BINARY_DIR}" --out "${CMAKE_CURRENT_BINARY_DIR}/Temporary/bench-smoke"
    --scenes engine --np 1,2 --rounds 1 --repeat 1 --size 64x64)
set_tests_properties(MPI.BenchmarkSmoke PROPERTIES
  PASS_REGULAR_EXPRESSION "wrote .*bench-smoke/README.md")
get_property(mpi_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${mpi_tests} PROPERTIES LABELS mpi TIMEOUT 120)
set_tests_properties(MPI.NoHang PROPERTIES TIMEOUT 900)
# Nine mpiexec runs in turn, each under its own timeout that names the step
# that hangs: the test's own limit must not cut them short. Under two busy
# loops on both cores it took 52-112 s, and once over the 120 s it had.
set_tests_properties(MPI.CommandLine PROPERTIES TIMEOUT 900)
set_tests_properties(MPI.NoHangUnderLoad PROPERTIES LABELS "mpi;slow" TIMEOUT 3600)

# vtkEntropyPartitioner: patches measured where they are held, assigned,
# moved to their owners, and rendered by the distributed mapper.
add_executable(apvPartitionerTest TestEntropyPartitioner.cxx)
target_link_libraries(apvPartitionerTest PRIVATE AdaptiveVolume::Rendering AdaptiveVolume::Filters
  VTK::ParallelMPI VTK::ParallelCore VTK::ImagingCore VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::CommonDataModel apv_warnings)
vtk_module_autoinit(TARGETS apvPartitionerTest MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
set(partitioner_tests)
foreach(np 1 2 3 4)
  foreach(input pieces replicated blocks)
    foreach(method paper contiguous round-robin lpt)
      add_test(NAME MPI.Partitioner.np${np}.${input}.${method}
        COMMAND ${mpirun} -np ${np} $<TARGET_FILE:apvPartitionerTest> --input ${input} --method ${method})
      list(APPEND partitioner_tests MPI.Partitioner.np${np}.${input}.${method})
    endforeach()
  endforeach()
endforeach()
add_test(NAME MPI.Partitioner.np3.samplesCost
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvPartitionerTest> --cost samples --method lpt)
# An exact patch count (of the whole volume: a piece boundary inside a
# lattice brick cuts it in two); and fewer patches than processes (two
# processes render nothing).
add_test(NAME MPI.Partitioner.np2.patchCount
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvPartitionerTest> --input replicated --patches 12)
add_test(NAME MPI.Partitioner.np4.fewerPatchesThanProcesses
  COMMAND ${mpirun} -np 4 $<TARGET_FILE:apvPartitionerTest> --input replicated --patches 2)
# Bad and hard input: one process's array has three components (an error
# everywhere, no hang); NaN holes; constant patches (entropy 0).
add_test(NAME MPI.Partitioner.BadInput.components
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvPartitionerTest> --bad components)
add_test(NAME MPI.Partitioner.np2.nan
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvPartitionerTest> --bad nan)
add_test(NAME MPI.Partitioner.np2.constant
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvPartitionerTest> --bad constant --method lpt)
add_test(NAME MPI.Partitioner.np3.multiblock
  COMMAND ${mpirun} -np 3 $<TARGET_FILE:apvPartitionerTest> --input multiblock --method paper)
# Empty blocks among the patches: left out.
add_test(NAME MPI.Partitioner.np2.emptyBlocks
  COMMAND ${mpirun} -np 2 $<TARGET_FILE:apvPartitionerTest> --input blocks --bad empty)
set_tests_properties(MPI.Partitioner.np3.samplesCost MPI.Partitioner.np2.patchCount
  MPI.Partitioner.np4.fewerPatchesThanProcesses MPI.Partitioner.BadInput.components
  MPI.Partitioner.np2.nan MPI.Partitioner.np2.constant MPI.Partitioner.np2.emptyBlocks
  MPI.Partitioner.np3.multiblock
  ${partitioner_tests}
  PROPERTIES LABELS mpi TIMEOUT 120)

# Patches on disk with their metadata: written, read back on their owners
# (the metadata first), a time series, and bad files.
add_executable(apvPatchFilesTest TestEntropyPatchFiles.cxx)
target_link_libraries(apvPatchFilesTest PRIVATE AdaptiveVolume::Rendering AdaptiveVolume::Filters
  VTK::ParallelMPI VTK::ParallelCore VTK::ImagingCore VTK::IOXML VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::CommonDataModel nlohmann_json::nlohmann_json apv_warnings)
vtk_module_autoinit(TARGETS apvPatchFilesTest MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
set(patch_file_tests)
foreach(np 1 2 3)
  foreach(mode roundtrip series bad)
    add_test(NAME MPI.PatchFiles.np${np}.${mode}
      COMMAND ${mpirun} -np ${np} $<TARGET_FILE:apvPatchFilesTest> --mode ${mode}
        --dir "${CMAKE_CURRENT_BINARY_DIR}/Temporary/patch-files")
    list(APPEND patch_file_tests MPI.PatchFiles.np${np}.${mode})
  endforeach()
endforeach()
# Process counts that do not match: written on np - 1, read on np and 1.
foreach(np 2 3)
  add_test(NAME MPI.PatchFiles.np${np}.recount
    COMMAND ${mpirun} -np ${np} $<TARGET_FILE:apvPatchFilesTest> --mode recount
      --dir "${CMAKE_CURRENT_BINARY_DIR}/Temporary/patch-files")
  list(APPEND patch_file_tests MPI.PatchFiles.np${np}.recount)
endforeach()
set_tests_properties(${patch_file_tests} PROPERTIES LABELS mpi TIMEOUT 120)
set_tests_properties(MPI.PatchFiles.np2.roundtrip PROPERTIES FIXTURES_SETUP apv_patch_files)

# The partition benchmark's smoke run: it runs, parses, simulates and
# writes its report (tiny images; the figures mean nothing).
add_test(NAME MPI.PartitionBenchmarkSmoke
  COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/Testing/Bench/bench_partition.py"
    --build "${PROJECT_BINARY_DIR}" --out "${CMAKE_CURRENT_BINARY_DIR}/Temporary/partition-smoke"
    --scenes engine --np 2 --simulate 2,16 --rounds 1 --repeat 1 --size 48x48)
set_tests_properties(MPI.PartitionBenchmarkSmoke PROPERTIES LABELS mpi TIMEOUT 300
  PASS_REGULAR_EXPRESSION "wrote .*partition-smoke/README.md")
