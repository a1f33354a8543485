# ParaView reads our XDMF: the unit-test binary writes two small series (fixture), then
# pvpython opens each master .xmf with "XDMF Reader" (and Xdmf3ReaderT when present) and
# checks the point count, the array names and the time steps. Skips (code 77) without pvpython.
find_program(AMALGAM_PVPYTHON NAMES pvpython pvpython3 DOC "ParaView's python, for the XDMF reader test")

add_test(NAME io.xdmf_fixture COMMAND amalgam_unit_tests "[io_fixture]"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
set_tests_properties(io.xdmf_fixture PROPERTIES LABELS "unit;io" FIXTURES_SETUP io_xdmf_fixture TIMEOUT 120)
set_property(TEST io.xdmf_fixture APPEND PROPERTY ENVIRONMENT
  "AMALGAM_IO_FIXTURE_DIR=${CMAKE_BINARY_DIR}/tests/io_fixture")

foreach(dim 2 3)
  set(_name io.pvpython_xdmf_${dim}d)
  if(AMALGAM_PVPYTHON)
    add_test(NAME ${_name}
      COMMAND ${AMALGAM_PVPYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_xdmf_pvpython.py
        ${CMAKE_BINARY_DIR}/tests/io_fixture/${dim}d/particles.xmf
        --points 50 --times 0,0.25,0.5
        --arrays v,a,rho,p,drho,m,id,kind,material
        --rho-base 1000 --id-range 0,49 --dim ${dim})
  else()
    add_test(NAME ${_name}
      COMMAND sh -c "echo 'pvpython was not found when CMake configured: skipping the ParaView XDMF check'; exit 77")
  endif()
  set_tests_properties(${_name} PROPERTIES LABELS "unit;io" FIXTURES_REQUIRED io_xdmf_fixture
    SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The fixture files are closed, but do not let HDF5 file locks (unsupported on some file systems) fail the read.
  set_property(TEST ${_name} APPEND PROPERTY ENVIRONMENT "HDF5_USE_FILE_LOCKING=FALSE")
endforeach()
