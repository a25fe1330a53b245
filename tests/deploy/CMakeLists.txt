flexmap_test(deploy TORCH
  test_export_model.cpp
)
# A program that links libtorch only (no project library): the export must run there.
add_executable(plain_loader plain_loader.cpp)
target_link_libraries(plain_loader PRIVATE ${TORCH_LIBRARIES})
add_dependencies(test_deploy plain_loader)
target_compile_definitions(test_deploy PRIVATE FLEXMAP_PLAIN_LOADER="$<TARGET_FILE:plain_loader>"
                                               FLEXMAP_PROJECT_VERSION="${PROJECT_VERSION}")
