# Running a trained model over a dataset (docs/design.md section 5): prediction, model evaluation,
# and the images -> model input conversion. Eval and export use it without the training library.
flexmap_area(inference TORCH
  SOURCES
    image_tensor.cpp
    predict.cpp
    model_evaluation.cpp
  DEPS
    flexmap_core flexmap_distributed flexmap_data flexmap_data_registry flexmap_model flexmap_evaluation opencv_core opencv_imgproc
    opencv_imgcodecs
)
