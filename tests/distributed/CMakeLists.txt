flexmap_test(distributed TORCH
  test_environment.cpp
  test_communicator.cpp
  test_gradient_buckets.cpp
  test_launcher.cpp
)
