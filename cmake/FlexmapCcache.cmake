# ccache when found. The sloppiness settings let ccache cache translation units that use the
# precompiled header (otherwise every PCH user is a cache miss); CCACHE_BASEDIR + NOHASHDIR make
# paths inside the source tree relative, so a fresh clone in another folder (CI) hits the cache.
find_program(FLEXMAP_CCACHE ccache)
if(FLEXMAP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime"
      "CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}"
      CCACHE_NOHASHDIR=1
      ${FLEXMAP_CCACHE})
  message(STATUS "flexmap: using ccache ${FLEXMAP_CCACHE}")
endif()
