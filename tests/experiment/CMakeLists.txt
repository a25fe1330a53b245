flexmap_test(experiment TORCH
  test_experiment_config.cpp
  test_shipped_configs.cpp
  test_env_info.cpp
  test_layering.cpp
  test_config_mutation.cpp
  test_benchmark_presets.cpp
)
