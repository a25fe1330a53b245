# Helpers shared by every project target: warnings and sanitizers on project code only, one
# precompiled <torch/torch.h> reused by all targets that include libtorch, tcmalloc for executables.

add_library(flexmap_warnings INTERFACE)
target_compile_options(flexmap_warnings INTERFACE -Wall -Wextra)
# Sanitized builds compile project code at -O1 (the usual level for ASan: about half the compile
# time of -O3, stack traces that still name every frame); libtorch itself is not instrumented.
if(FLEXMAP_SANITIZE STREQUAL "address")
  set(flexmap_sanitize_flags -fsanitize=address)
elseif(FLEXMAP_SANITIZE STREQUAL "undefined")
  set(flexmap_sanitize_flags -fsanitize=undefined -fno-sanitize-recover=undefined)
elseif(FLEXMAP_SANITIZE STREQUAL "address,undefined")
  set(flexmap_sanitize_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined)
elseif(NOT FLEXMAP_SANITIZE STREQUAL "")
  message(FATAL_ERROR "FLEXMAP_SANITIZE must be empty, 'address', 'undefined' or 'address,undefined' "
                      "(got '${FLEXMAP_SANITIZE}')")
endif()
if(flexmap_sanitize_flags)
  target_compile_options(flexmap_warnings INTERFACE ${flexmap_sanitize_flags} -O1 -fno-omit-frame-pointer)
  target_link_options(flexmap_warnings INTERFACE ${flexmap_sanitize_flags})
endif()

# The precompiled header: built once in flexmap_pch, reused by every target that includes torch.
add_library(flexmap_pch OBJECT ${PROJECT_SOURCE_DIR}/cmake/pch_stub.cpp)
target_link_libraries(flexmap_pch PUBLIC ${TORCH_LIBRARIES} flexmap_warnings)
target_precompile_headers(flexmap_pch PRIVATE <torch/torch.h>)

# flexmap_use_pch(<target>): give <target> the shared precompiled header.
function(flexmap_use_pch target)
  target_precompile_headers(${target} REUSE_FROM flexmap_pch)
endfunction()

# flexmap_executable(<target> [TORCH] <sources...>): an app, benchmark or test binary. TORCH gives it
# the shared precompiled <torch/torch.h>; binaries that do not include libtorch go without it, so
# they compile fast and ccache can reuse them across clones (a PCH user misses whenever the PCH
# was rebuilt in another folder).
function(flexmap_executable target)
  cmake_parse_arguments(ARG "TORCH" "" "" ${ARGN})
  add_executable(${target} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${target} PRIVATE flexmap flexmap_warnings)
  if(ARG_TORCH)
    flexmap_use_pch(${target})
  endif()
  if(FLEXMAP_USE_TCMALLOC AND NOT FLEXMAP_SANITIZE)
    # tcmalloc first, and kept even though nothing references it by symbol.
    target_link_libraries(${target} PRIVATE -Wl,--no-as-needed ${FLEXMAP_TCMALLOC} -Wl,--as-needed)
    target_compile_definitions(${target} PRIVATE FLEXMAP_WITH_TCMALLOC=1)
  endif()
endfunction()

# flexmap_area(<area> SOURCES <files...> [DEPS <targets...>] [TORCH]): the library of one area,
# flexmap_<area>, added to the umbrella target `flexmap`. TORCH gives it libtorch and the shared PCH.
function(flexmap_area area)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  set(target flexmap_${area})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE flexmap_warnings)
  if(ARG_TORCH)
    target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
    flexmap_use_pch(${target})
  endif()
  target_link_libraries(flexmap INTERFACE ${target})
endfunction()
