# What the found libtorch asks of the project (included by third_party/dependencies.cmake right
# after find_package(Torch)):
#
# - The C++ standard: libtorch's headers say which standard they need in torch/all.h and
#   ATen/ATen.h (`#error C++<N> or later compatible compiler is required to use PyTorch` under
#   `__cplusplus < <value>L`): C++17 in 2.x, C++20 in the releases whose headers ask for it
#   (2.14 in Debian forky). The project builds with the newer of C++17 and that;
#   -DFLEXMAP_CXX_STANDARD=<17|20|23> overrides it.
# - CUDA::nvToolsExt: the CUDA builds of libtorch 2.x whose config did not find NVTX3 link the
#   target torch::nvtoolsext to CUDA::nvToolsExt, which FindCUDAToolkit no longer defines from
#   CUDA 12.9 on (the library was removed; NVTX3 is header-only). Configure then fails at generate
#   time. flexmap_guard_nvtoolsext() defines CUDA::nvToolsExt as NVTX3's headers (CUDA::nvtx3, or
#   an empty interface when even that is missing: libtorch's own libraries are already linked).

# flexmap_torch_cxx_standard(<out-var> <header>...): the newest standard the headers that exist
# among <header>... require (17 when they state none); a FATAL_ERROR when none exists.
function(flexmap_torch_cxx_standard out)
  set(standard 17)
  set(found "")
  foreach(header IN LISTS ARGN)
    if(NOT EXISTS "${header}")
      continue()
    endif()
    set(found "${header}")
    file(STRINGS "${header}" guards REGEX "__cplusplus < [0-9]+L")
    foreach(line IN LISTS guards)
      # __cplusplus is 201703L for C++17, 202002L for C++20, 202302L for C++23
      string(REGEX MATCH "__cplusplus < 20([0-9][0-9])[0-9][0-9]L" _ "${line}")
      if(CMAKE_MATCH_1 AND CMAKE_MATCH_1 GREATER standard)
        set(standard ${CMAKE_MATCH_1})
      endif()
    endforeach()
  endforeach()
  if(NOT found)
    message(FATAL_ERROR "flexmap: none of ${ARGN} exists: not a libtorch include folder "
                        "(-DFLEXMAP_CXX_STANDARD=17 or 20 skips the check)")
  endif()
  set(${out} ${standard} PARENT_SCOPE)
endfunction()

function(flexmap_guard_nvtoolsext)
  if(TARGET torch::nvtoolsext AND NOT TARGET CUDA::nvToolsExt)
    add_library(CUDA::nvToolsExt INTERFACE IMPORTED)
    if(TARGET CUDA::nvtx3)
      target_link_libraries(CUDA::nvToolsExt INTERFACE CUDA::nvtx3)
    endif()
    message(STATUS "flexmap: CUDA::nvToolsExt is missing (CUDA >= 12.9): defined as NVTX3's headers for torch::nvtoolsext")
  endif()
endfunction()
