# Copied into <prefix>/usr/lib/x86_64-linux-gnu/cmake/opencv4/ by scripts/gpu_check/prefix.sh
# (docs/gpu_check.md). OpenCV's CMake config checks that the files of all its 56 modules exist; the
# prefix has three (core, imgproc, imgcodecs: what FlexMap links). OpenCVModules.cmake includes every
# OpenCVModules-*.cmake in name order before that check, so this file, sorting after
# OpenCVModules-release.cmake, keeps only the modules whose files are present in the check.
set(_flexmap_present)
foreach(_flexmap_t IN LISTS _cmake_import_check_targets)
  set(_flexmap_ok TRUE)
  foreach(_flexmap_f IN LISTS "_cmake_import_check_files_for_${_flexmap_t}")
    if(NOT EXISTS "${_flexmap_f}")
      set(_flexmap_ok FALSE)
    endif()
  endforeach()
  if(_flexmap_ok)
    list(APPEND _flexmap_present ${_flexmap_t})
  endif()
endforeach()
set(_cmake_import_check_targets ${_flexmap_present})
