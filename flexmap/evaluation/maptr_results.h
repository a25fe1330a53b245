#pragma once
// MapTR's nuScenes result file, read as hustvl/MapTR writes it (CustomNuScenesLocalMapDataset.
// _format_bbox -> nuscmap_results.json, through mmcv.dump):
//   {"meta": {"use_camera": ..., ...},              the modality dict (not used)
//    "results": [{"sample_token": "<nuScenes sample token>",
//                 "vectors": [{"pts": [[x, y], ...], "pts_num": N, "cls_name": "divider",
//                              "type": 0, "confidence_level": 0.93}, ...]}, ...]}
// Points are metres in MapTR's LiDAR axes around lidar2global (nuScenes LIDAR_TOP: x right,
// y forward). This project's nuScenes sample frame is the same patch frame with x forward and
// y left (geometry/patch_frame.h), so (x, y) becomes (y, -x) exactly. The result is an ego-frame
// prediction file (meta.frame "ego", one frame per sample) for ego_predictions.h.
//
// Checks (each an input error naming the file and results[i] (token): vectors[j].field): the
// document is an object with "results", a list; every result has a string "sample_token", unique,
// and a list "vectors"; every vector has "pts" (>= 2 finite [x, y] points), "pts_num" equal to
// their number, "cls_name" one of `classes`, a finite "confidence_level" and, when present, an
// integer "type". Other keys are skipped.
#include <string>
#include <vector>

#include "flexmap/evaluation/result_file.h"

namespace flexmap::evaluation {

enum class PredictionFormat {
  kFlexMap,  // {"meta", "frames"}: docs/design.md 4.1, view or ego frame
  kMapTR,    // {"meta", "results"}: MapTR's nuscmap_results.json
};

// "FlexMap result file" / "MapTR nuscmap_results.json".
const char* format_name(PredictionFormat format);

// The kind of a prediction file from its top-level keys (values are skipped, not parsed). An input
// error naming the file for malformed JSON or a document of neither kind.
PredictionFormat prediction_format(const std::string& path);

// A MapTR result file as ego-frame predictions with `classes` (the evaluation's class names).
ResultFile read_maptr_results(const std::string& path, const std::vector<std::string>& classes);
// The same from text in memory; `source` prefixes errors.
ResultFile parse_maptr_results(const std::string& text, const std::vector<std::string>& classes,
                               const std::string& source);

}  // namespace flexmap::evaluation
