# Configure-time checks of cmake/FlexmapTorchCompat.cmake, run by the test `cmake_torch_compat`
# (tests/CMakeLists.txt): configure + generate of this project must succeed. Build nothing.
#   -DFLEXMAP_SKIP_GUARD=ON leaves the nvToolsExt guard out: generate must then fail (the test
#   `cmake_torch_compat_unguarded` expects that failure, naming CUDA::nvToolsExt).
cmake_minimum_required(VERSION 3.18)
project(flexmap_cmake_checks LANGUAGES C)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/../../cmake")
include(FlexmapTorchCompat)

# The C++ standard read from torch/all.h: libtorch 1.13 (C++14 guard), 2.x (C++17), 2.14 (C++20).
foreach(case "201402L:17" "201703L:17" "202002L:20" "202302L:23")
  string(REPLACE ":" ";" case "${case}")
  list(GET case 0 value)
  list(GET case 1 expected)
  set(all_h "${CMAKE_CURRENT_BINARY_DIR}/all_${value}.h")
  file(WRITE "${all_h}" "#pragma once\n\n#if !defined(_MSC_VER) && __cplusplus < ${value}\n#error C++ or later compatible compiler is required to use PyTorch.\n#endif\n")
  flexmap_torch_cxx_standard(standard "${all_h}")
  if(NOT standard EQUAL expected)
    message(FATAL_ERROR "torch/all.h guarding __cplusplus < ${value}: C++${standard}, expected C++${expected}")
  endif()
endforeach()
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/all_none.h" "#pragma once\n")
flexmap_torch_cxx_standard(standard "${CMAKE_CURRENT_BINARY_DIR}/all_none.h")
if(NOT standard EQUAL 17)
  message(FATAL_ERROR "torch/all.h without a guard: C++${standard}, expected C++17")
endif()
# The newest guard of several headers (torch/all.h C++17, ATen/ATen.h C++20), missing ones ignored.
flexmap_torch_cxx_standard(standard "${CMAKE_CURRENT_BINARY_DIR}/missing.h" "${CMAKE_CURRENT_BINARY_DIR}/all_201703L.h"
                           "${CMAKE_CURRENT_BINARY_DIR}/all_202002L.h")
if(NOT standard EQUAL 20)
  message(FATAL_ERROR "a C++17 and a C++20 guard: C++${standard}, expected C++20")
endif()

# libtorch's CUDA config without NVTX3 on CUDA >= 12.9: torch::nvtoolsext -> CUDA::nvToolsExt,
# which FindCUDAToolkit no longer defines.
add_library(torch::nvtoolsext INTERFACE IMPORTED)
set_property(TARGET torch::nvtoolsext PROPERTY INTERFACE_LINK_LIBRARIES CUDA::nvToolsExt)
if(NOT FLEXMAP_SKIP_GUARD)
  flexmap_guard_nvtoolsext()
  if(NOT TARGET CUDA::nvToolsExt)
    message(FATAL_ERROR "flexmap_guard_nvtoolsext defined no CUDA::nvToolsExt")
  endif()
endif()
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/consumer.c" "int main(void) { return 0; }\n")
add_executable(consumer "${CMAKE_CURRENT_BINARY_DIR}/consumer.c")
target_link_libraries(consumer PRIVATE torch::nvtoolsext)
