# MPI tests: one Catch2 binary (tests/mpi/*.cpp, its own main), run at each rank count of
# AMALGAM_MPI_TEST_RANKS (1;2;4) under mpiexec with --oversubscribe (the dev box has 2 cores).
# ctest names: mpi.<area>.np<N>; labels mpi and the area of the suite (domain decomposition: core,
# plus the fluid, io, deck and solid cases it holds). PROCESSORS N keeps `ctest -j` from piling
# rank counts on the cores; one OpenMP thread per rank.
file(GLOB AMALGAM_MPI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
if(AMALGAM_MPI_TEST_SOURCES)
  add_executable(amalgam_mpi_tests ${AMALGAM_MPI_TEST_SOURCES})
  target_link_libraries(amalgam_mpi_tests PRIVATE amalgam::core Catch2::Catch2)
  target_compile_definitions(amalgam_mpi_tests PRIVATE
    AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AMALGAM_BINARY_DIR="${CMAKE_BINARY_DIR}")

  foreach(n ${AMALGAM_MPI_TEST_RANKS})
    foreach(area core fluid io deck solid stability)
      set(_name mpi.${area}.np${n})
      amalgam_rank_spec(_spec "[mpi][${area}]" ${n})
      add_test(NAME ${_name}
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${n} --oversubscribe ${MPIEXEC_PREFLAGS}
                $<TARGET_FILE:amalgam_mpi_tests> ${MPIEXEC_POSTFLAGS} "${_spec}" --durations yes
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
      set_tests_properties(${_name} PROPERTIES LABELS "mpi;${area}" PROCESSORS ${n} TIMEOUT 900
        SKIP_REGULAR_EXPRESSION "No test cases matched")
      set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1")
      set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
      set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT "OMP_NUM_THREADS=1")
      set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT "HDF5_USE_FILE_LOCKING=FALSE")
    endforeach()
  endforeach()
  # every MPI test case must carry [mpi] and one of the areas above
  add_test(NAME mpi.untagged COMMAND amalgam_mpi_tests "~[core]~[fluid]~[io]~[deck]~[solid]~[stability]" --list-test-names-only)
  set_tests_properties(mpi.untagged PROPERTIES LABELS mpi FAIL_REGULAR_EXPRESSION "[A-Za-z]")
  set_property(TEST mpi.untagged APPEND PROPERTY ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1")
  set_property(TEST mpi.untagged APPEND PROPERTY ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endif()
