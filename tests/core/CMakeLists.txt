flexmap_test(core TORCH
  test_error.cpp
  test_json.cpp
  test_config_tree.cpp
  test_config_reader.cpp
  test_progress.cpp
  test_atomic_file.cpp
  test_work_dir_lock.cpp
  test_command_line.cpp
  test_text.cpp
  test_memory_usage.cpp
  test_state_dict.cpp
  test_torch_zip.cpp
  test_pickle_safety.cpp
  test_state_dict_mutation.cpp
  test_safetensors.cpp
)
