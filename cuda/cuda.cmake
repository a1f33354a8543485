# CUDA backend build settings, included by the top-level CMakeLists.txt when
# AMALGAM_ENABLE_CUDA is on (after amalgam_core is defined; same directory scope).
#
# - Every nvcc warning is an error in CUDA translation units (CI compiles them without a GPU),
#   on top of the top-level --Werror cross-execution-space-call.
# - Every cuda/*_fast.cu (neighbor_kernels_fast.cu, solid_kernels_fast.cu) is the same kernel
#   source as its *_precise.cu twin, built with approximate single-precision division and
#   square root (StepperOptions::fast_math).
target_compile_options(amalgam_core PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--Werror=all-warnings --Werror=ext-lambda-captures-this>)
file(GLOB AMALGAM_CUDA_FAST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cuda/*_fast.cu)
set_source_files_properties(${AMALGAM_CUDA_FAST_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-prec-div=false;-prec-sqrt=false;-ftz=true")
