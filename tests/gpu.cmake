# GPU tests (only when the CUDA backend is built): one Catch2 binary from tests/gpu/test_*.cpp
# comparing every GPU stage and whole steps with the CPU Simulation. Without a CUDA device the
# binary prints "no CUDA device: skipping" and returns 77, which ctest shows as skipped.
# Areas: fluid (test_gpu_fluid.cpp, test_gpu_validation.cpp), solid (test_gpu_solid.cpp).
# Also: the GPU benchmark programs (tests/gpu/bench_fluid.cpp, run by scripts/bench-gpu;
# tests/gpu/bench_solid.cpp, run by scripts/bench-gpu-solid) and a compute-sanitizer memcheck
# run of the short test cases ("[memcheck]": fluid and solid).
if(NOT AMALGAM_ENABLE_CUDA)
  return()
endif()

file(GLOB AMALGAM_GPU_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/test_*.cpp)
add_executable(amalgam_gpu_tests ${AMALGAM_GPU_TESTS} ${CMAKE_CURRENT_SOURCE_DIR}/gpu/main_gpu.cpp)
target_link_libraries(amalgam_gpu_tests PRIVATE amalgam::core Catch2::Catch2)
target_compile_definitions(amalgam_gpu_tests PRIVATE
  AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AMALGAM_BINARY_DIR="${CMAKE_BINARY_DIR}")
target_compile_options(amalgam_gpu_tests PRIVATE -Wall -Wextra)

amalgam_register_areas(amalgam_gpu_tests gpu fluid solid)
set_tests_properties(gpu.fluid gpu.solid gpu.untagged PROPERTIES RESOURCE_LOCK gpu SKIP_RETURN_CODE 77)

find_program(AMALGAM_COMPUTE_SANITIZER compute-sanitizer HINTS ${CUDAToolkit_BIN_DIR} DOC "CUDA compute-sanitizer")
if(AMALGAM_COMPUTE_SANITIZER)
  add_test(NAME gpu.fluid_memcheck
    COMMAND ${AMALGAM_COMPUTE_SANITIZER} --tool memcheck --error-exitcode 1
      $<TARGET_FILE:amalgam_gpu_tests> "[memcheck]"
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
else()
  add_test(NAME gpu.fluid_memcheck
    COMMAND sh -c "echo 'compute-sanitizer was not found when CMake configured: skipping'; exit 77")
endif()
set_tests_properties(gpu.fluid_memcheck PROPERTIES LABELS "gpu;fluid;solid" RESOURCE_LOCK gpu
  SKIP_RETURN_CODE 77 TIMEOUT 1800)

add_executable(amalgam_bench_gpu ${CMAKE_CURRENT_SOURCE_DIR}/gpu/bench_fluid.cpp)
target_link_libraries(amalgam_bench_gpu PRIVATE amalgam::core CUDA::cudart)
target_compile_definitions(amalgam_bench_gpu PRIVATE AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(amalgam_bench_gpu PRIVATE -Wall -Wextra)

# The solid scenes of the paper's Table 2 (jelly drop, sand columns a = 0.9 / 2.0, each also
# at 10x the particles) on the GPU or, for comparison, on the CPU path (--device cpu).
add_executable(amalgam_bench_solid ${CMAKE_CURRENT_SOURCE_DIR}/gpu/bench_solid.cpp)
target_link_libraries(amalgam_bench_solid PRIVATE amalgam::core)
target_compile_definitions(amalgam_bench_solid PRIVATE AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(amalgam_bench_solid PRIVATE -Wall -Wextra)

# Several ranks sharing the GPU(s): tests/gpu_mpi, run at each rank count of
# AMALGAM_MPI_TEST_RANKS; ctest names gpu.mpi.<area>.np<N>, labels gpu, mpi and the area.
add_executable(amalgam_gpu_mpi_tests ${CMAKE_CURRENT_SOURCE_DIR}/gpu_mpi/test_gpu_ranks.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mpi/main_mpi.cpp)
target_link_libraries(amalgam_gpu_mpi_tests PRIVATE amalgam::core Catch2::Catch2 MPI::MPI_CXX)
target_compile_definitions(amalgam_gpu_mpi_tests PRIVATE AMALGAM_MPI_TESTS_NEED_GPU
  AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AMALGAM_BINARY_DIR="${CMAKE_BINARY_DIR}")
target_compile_options(amalgam_gpu_mpi_tests PRIVATE -Wall -Wextra)
foreach(n ${AMALGAM_MPI_TEST_RANKS})
  foreach(area fluid solid)
    set(_name gpu.mpi.${area}.np${n})
    amalgam_rank_spec(_spec "[mpi][gpu][${area}]" ${n})
    add_test(NAME ${_name}
      COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${n} --oversubscribe ${MPIEXEC_PREFLAGS}
              $<TARGET_FILE:amalgam_gpu_mpi_tests> ${MPIEXEC_POSTFLAGS} "${_spec}" --durations yes
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    set_tests_properties(${_name} PROPERTIES LABELS "gpu;mpi;${area}" PROCESSORS ${n} TIMEOUT 900
      RESOURCE_LOCK gpu SKIP_RETURN_CODE 77 SKIP_REGULAR_EXPRESSION "No test cases matched")
    set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;HDF5_USE_FILE_LOCKING=FALSE")
  endforeach()
endforeach()
