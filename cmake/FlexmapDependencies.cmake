# Third-party packages (Debian's, installed by scripts/install_deps.sh). libtorch comes through
# find_package(Torch): pass -DCMAKE_PREFIX_PATH=/path/to/libtorch for a libtorch 2.x + CUDA build.
find_package(Torch REQUIRED)
find_package(Threads REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GEOS 3.8 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

message(STATUS "flexmap: libtorch ${Torch_VERSION} (${TORCH_LIBRARIES})")

# Debian's yaml-cpp 0.7 exports the plain target name; newer releases export yaml-cpp::yaml-cpp.
if(TARGET yaml-cpp::yaml-cpp)
  set(FLEXMAP_YAML_TARGET yaml-cpp::yaml-cpp)
else()
  set(FLEXMAP_YAML_TARGET yaml-cpp)
endif()

if(FLEXMAP_USE_TCMALLOC)
  find_library(FLEXMAP_TCMALLOC NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
  if(NOT FLEXMAP_TCMALLOC)
    message(FATAL_ERROR "tcmalloc_minimal not found: install libgoogle-perftools-dev "
                        "(scripts/install_deps.sh) or configure with -DFLEXMAP_USE_TCMALLOC=OFF")
  endif()
  message(STATUS "flexmap: linking executables against ${FLEXMAP_TCMALLOC}")
endif()
