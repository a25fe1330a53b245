flexmap_test(core TORCH
  test_error.cpp
  test_config_tree.cpp
  test_config_reader.cpp
  test_progress.cpp
  test_atomic_file.cpp
  test_work_dir_lock.cpp
  test_command_line.cpp
  test_text.cpp
  test_memory_usage.cpp
)
