# The training library (docs/design.md 1.5): targets, matcher, losses, optimiser and schedule, the
# trainer and its hooks, checkpoints.
flexmap_area(training TORCH
  SOURCES
    targets.cpp
    hungarian.cpp
    matcher.cpp
    losses.cpp
    optimizer.cpp
    lr_schedule.cpp
    pv_seg_targets.cpp
    class_ce_loss.cpp
    batch_loader.cpp
    checkpoint.cpp
    training_loss.cpp
    step_agreement.cpp
    trainer.cpp
    loss_curve.cpp
    train_hooks.cpp
  DEPS
    flexmap_core flexmap_io flexmap_distributed flexmap_geometry flexmap_data flexmap_data_registry flexmap_model flexmap_evaluation flexmap_inference
    nlohmann_json::nlohmann_json
)
