# One Catch2 binary per area (tests/<area>/*.cpp, test files named after the files they test).
# Every test case is registered with CTest; cases tagged [slow] are left out of the default run and registered as
# one `<binary>_slow` entry with the label "slow" (ctest -L slow runs them). --warn NoTests (Catch2
# 2; UnmatchedTestSpec in Catch2 3) makes a test name that matches nothing fail instead of passing
# silently.
# Catch2 3 where the system has it (Debian 13 and later: a compiled library), else Catch2 2 (Debian
# 12: header-only). The sources are the same for both (tests/support/catch.h).
find_package(Catch2 3 QUIET)
if(NOT Catch2_FOUND)
  find_package(Catch2 2 REQUIRED)
endif()
message(STATUS "flexmap: Catch2 ${Catch2_VERSION}")
include(Catch)
add_library(flexmap_catch2 INTERFACE)
target_link_libraries(flexmap_catch2 INTERFACE Catch2::Catch2)
target_compile_definitions(flexmap_catch2 INTERFACE FLEXMAP_CATCH2_MAJOR=${Catch2_VERSION_MAJOR})
# The warning that fails a test spec matching no test case.
if(Catch2_VERSION_MAJOR GREATER_EQUAL 3)
  set(FLEXMAP_CATCH2_UNMATCHED UnmatchedTestSpec)
else()
  set(FLEXMAP_CATCH2_UNMATCHED NoTests)
endif()

# The OpenMP / OpenBLAS start-up settings (core/threading/runtime_env.h) as test properties: tests
# run two at a time on two cores, so one BLAS thread each. Catch2 v2's catch_discover_tests cannot
# pass a list-valued ENVIRONMENT to the tests it discovers (only the first entry arrives), so the
# test binaries also set the missing ones themselves (tests/main.cpp).
set(FLEXMAP_TEST_ENV OMP_WAIT_POLICY=PASSIVE OPENBLAS_NUM_THREADS=1 OPENBLAS_THREAD_TIMEOUT=4)

add_library(flexmap_test_main OBJECT main.cpp)
target_link_libraries(flexmap_test_main PUBLIC flexmap_catch2)
target_include_directories(flexmap_test_main PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)

# flexmap_test(<area> [TORCH] <sources...>): TORCH for test files that include libtorch.
function(flexmap_test area)
  set(target test_${area})
  flexmap_executable(${target} ${ARGN} $<TARGET_OBJECTS:flexmap_test_main>)
  target_link_libraries(${target} PRIVATE flexmap_catch2)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${target} PRIVATE FLEXMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catch_discover_tests(${target}
    TEST_SPEC "~[slow]"
    EXTRA_ARGS --warn ${FLEXMAP_CATCH2_UNMATCHED}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "${FLEXMAP_TEST_ENV}")
  # A binary without [slow] cases reports its slow entry as skipped, not passed.
  add_test(NAME ${target}_slow COMMAND ${target} "[slow]" --warn ${FLEXMAP_CATCH2_UNMATCHED} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${target}_slow PROPERTIES LABELS slow SKIP_REGULAR_EXPRESSION "No test cases matched"
                       ENVIRONMENT "${FLEXMAP_TEST_ENV}")
  # The binary's [device] cases as one entry labelled "device" (ctest -L device: scripts/gpu_check.sh
  # runs them with FLEXMAP_TEST_DEVICE=cuda). The default run leaves the label out: the same cases
  # already run one by one on the CPU there.
  add_test(NAME ${target}_device COMMAND ${target} "[device]" --warn ${FLEXMAP_CATCH2_UNMATCHED} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${target}_device PROPERTIES LABELS device SKIP_REGULAR_EXPRESSION "No test cases matched"
                       ENVIRONMENT "${FLEXMAP_TEST_ENV}")
endfunction()

foreach(area core io distributed geometry data model evaluation inference training deploy experiment e2e)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# The tree stays formatted (.clang-format, scripts/format.sh).
add_test(NAME format_check COMMAND bash scripts/format.sh --check WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Skipped (exit 77) where clang-format is another release than the one that defines the style.
set_tests_properties(format_check PROPERTIES ENVIRONMENT "${FLEXMAP_TEST_ENV}" SKIP_RETURN_CODE 77)
# cmake/FlexmapTorchCompat.cmake: the C++ standard read from torch/all.h and the nvToolsExt guard
# (configure + generate of tests/cmake); without the guard the same project must fail to generate.
add_test(NAME cmake_torch_compat
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/cmake -B ${CMAKE_CURRENT_BINARY_DIR}/cmake_torch_compat)
add_test(NAME cmake_torch_compat_unguarded
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/cmake -B ${CMAKE_CURRENT_BINARY_DIR}/cmake_torch_compat_unguarded
                 -DFLEXMAP_SKIP_GUARD=ON)
set_tests_properties(cmake_torch_compat_unguarded PROPERTIES PASS_REGULAR_EXPRESSION "CUDA::nvToolsExt")
# The JSON / result-file readers built alone with ASan + UBSan (about 2 minutes): slow.
add_test(NAME sanitize_json COMMAND bash scripts/sanitize_json.sh WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sanitize_json PROPERTIES LABELS slow
                     ENVIRONMENT "FLEXMAP_SANITIZE_DIR=${CMAKE_BINARY_DIR}/sanitize-json")
# The streamed evaluation (parsing threads matching frames) built alone with TSan: slow.
add_test(NAME sanitize_threads COMMAND bash scripts/sanitize_json.sh --thread WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sanitize_threads PROPERTIES LABELS slow
                     ENVIRONMENT "FLEXMAP_SANITIZE_DIR=${CMAKE_BINARY_DIR}/sanitize-threads")
