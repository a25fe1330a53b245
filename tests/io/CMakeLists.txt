flexmap_test(io TORCH
  test_json.cpp
  test_state_dict.cpp
  test_torch_zip.cpp
  test_pickle_safety.cpp
  test_state_dict_mutation.cpp
  test_safetensors.cpp
  test_arrow.cpp
  test_arrow_mutation.cpp
)
