#pragma once
// Result frames as bytes, exactly: every double, matrix and string as it is in memory (the text
// format writes rotations as quaternions, which do not round-trip a matrix bit for bit). For
// moving frames between the ranks of a multi-process evaluation (inference/model_evaluation.h);
// not a file format.
#include <string>
#include <vector>

#include "flexmap/evaluation/result_file.h"

namespace flexmap::evaluation {

std::string encode_frames(const std::vector<ResultFrame>& frames);

// Throws flexmap::Error (kInput) naming `source` when the bytes are truncated or malformed.
std::vector<ResultFrame> decode_frames(const std::string& bytes, const std::string& source);

}  // namespace flexmap::evaluation
