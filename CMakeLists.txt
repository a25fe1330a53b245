cmake_minimum_required(VERSION 3.18)
project(flexmap_cpp VERSION 0.1.0 LANGUAGES CXX)

# ---- options ---------------------------------------------------------------------------------
option(FLEXMAP_BUILD_TESTS "Build the Catch2 test suite" ON)
option(FLEXMAP_USE_TCMALLOC "Link apps and tests against tcmalloc_minimal" ON)
set(FLEXMAP_SANITIZE "" CACHE STRING "Sanitizer for project code: '', address, undefined or address,undefined")
set_property(CACHE FLEXMAP_SANITIZE PROPERTY STRINGS "" address undefined "address,undefined")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

include(FlexmapCcache)
include(${CMAKE_CURRENT_SOURCE_DIR}/third_party/dependencies.cmake)
include(FlexmapTargets)

add_subdirectory(flexmap)
add_subdirectory(apps)

if(FLEXMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
