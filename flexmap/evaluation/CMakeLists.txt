# The evaluation library (docs/design.md section 4): metrics, result files, reports, drawings.
flexmap_area(evaluation
  SOURCES
    result_file_parse.cpp
    result_file_read.cpp
    result_file_write.cpp
    frame_codec.cpp
    chamfer.cpp
    average_precision.cpp
    ego_predictions.cpp
    maptr_results.cpp
    evaluator.cpp
    evaluate.cpp
    miou.cpp
    scene_map.cpp
    report.cpp
    axis_ticks.cpp
    drawing.cpp
    pictures.cpp
  DEPS
    flexmap_geometry flexmap_io nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads
)
