// Internal to the formats layer: the shape that a YAML camera file must have before
// cv::FileStorage parses it.
//
// OpenCV's YAML parser (4.6, Debian's) loops forever on some malformed files: when the root
// collection ends before the text does, it steps over three bytes as if they were the "---" or
// "..." that separate YAML documents, whatever they are, and then never reaches the end
// (`%YAML:1.0\n -e\ng\n-` does not return; found by the camera fuzz harness, run alone in the
// Release build too). Every YAML camera file groundcal reads (OpenCV's calibration files, ROS
// camera_info) is one mapping whose keys start at column 0, so anything else is refused first.
#pragma once

#include <string>

namespace groundcal::internal {

// Whether `text` is YAML in cv::FileStorage's sense (neither XML nor JSON: its first
// non-whitespace character is not '<' or '{').
bool LooksLikeYaml(const std::string& text);

// Throws InputError "<path>: line N: <what>" unless `text`, read as YAML, is one mapping at
// column 0: after the directives (`%YAML:1.0`), comments, blank lines and an optional `---`, every
// line that starts at column 0 starts a key (a letter, a digit or '_') or is a comment; no second
// document (`---` or `...` after the first key); no key twice in one mapping (OpenCV keeps one
// of them without a word): "<path>: line N: the key 'K' again (first on line M)...".
void CheckYamlIsOneMapping(const std::string& path, const std::string& text);

}  // namespace groundcal::internal
