# CUDA backend build settings, included by the top-level CMakeLists.txt when
# AMALGAM_ENABLE_CUDA is on (after amalgam_core is defined; same directory scope).
#
# - Every nvcc warning is an error in CUDA translation units (CI compiles them without a GPU),
#   on top of the top-level --Werror cross-execution-space-call.
# - neighbor_kernels_fast.cu is the same kernel source as neighbor_kernels_precise.cu, built
#   with approximate single-precision division and square root (StepperOptions::fast_math).
target_compile_options(amalgam_core PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--Werror=all-warnings --Werror=ext-lambda-captures-this>)
set_source_files_properties(${CMAKE_SOURCE_DIR}/cuda/neighbor_kernels_fast.cu PROPERTIES
  COMPILE_OPTIONS "-prec-div=false;-prec-sqrt=false;-ftz=true")
