# One static library per area (docs/design.md section 5); `flexmap` links them all.
add_library(flexmap INTERFACE)

add_subdirectory(core)
foreach(area io distributed geometry data model evaluation inference training deploy experiment)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
