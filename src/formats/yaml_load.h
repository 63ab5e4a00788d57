// Loading YAML text for the formats module's readers (private to src/formats): never throws and never recurses
// without bound. yaml-cpp's parser recurses once per nesting level (its own guard allows 2000 levels, more than
// a small thread stack takes, the more so under the sanitizers) and throws exceptions of several types. Here a
// pre-scan rejects nesting deeper than kMaxYamlDepth with the line; yaml-cpp then runs on a thread of its own
// with a stack its 2000-level limit cannot exhaust (so the scan, a heuristic, is not what prevents a crash);
// every exception becomes an error naming the file (and line and column where yaml-cpp gives them).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

#include "tsattitude/base/result.h"

namespace tsattitude::formats {

// Far deeper than any tsattitude file (their nesting is at most 4), far shallower than a stack can take.
inline constexpr int kMaxYamlDepth = 64;
inline constexpr size_t kParserStackBytes = size_t{64} << 20;

// An upper bound of the nesting depth yaml-cpp will recurse to on `text` (flow brackets plus block levels), and
// the line (from 1) where it is greatest. Over-counts on odd input (brackets in plain scalars, quotes in
// comments); can be fooled into under-counting only by contrived input (a stray quote in a block scalar).
struct YamlDepth {
  int depth = 0;
  int line = 0;
};
YamlDepth yamlDepthBound(const std::string& text);

// The first document of `text`; an error names `source`.
Result<YAML::Node> loadYaml(const std::string& text, const std::string& source);

}  // namespace tsattitude::formats
