flexmap_test(training TORCH
  test_targets.cpp
  test_hungarian.cpp
  test_matcher.cpp
  test_losses.cpp
  test_optimizer.cpp
  test_lr_schedule.cpp
  test_pv_seg.cpp
  test_class_ce_loss.cpp
  test_batch_loader.cpp
  test_trainer.cpp
  test_step_agreement.cpp
  test_dataset_interface.cpp
  test_loss_curve.cpp
  test_training_loss.cpp
  test_device.cpp
)
# test_device.cpp says whether a CPU-only run is on a CUDA build of libtorch (no GPU present).
if(C10_CUDA_LIBRARY)
  target_compile_definitions(test_training PRIVATE FLEXMAP_WITH_CUDA=1)
endif()
