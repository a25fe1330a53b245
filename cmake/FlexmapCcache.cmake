# ccache when found. The sloppiness settings let ccache cache translation units that use the
# precompiled header (otherwise every PCH user is a cache miss).
find_program(FLEXMAP_CCACHE ccache)
if(FLEXMAP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime"
      ${FLEXMAP_CCACHE})
  message(STATUS "flexmap: using ccache ${FLEXMAP_CCACHE}")
endif()
