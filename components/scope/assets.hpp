#pragma once
// The scope's page and Chart.js (Debian's libjs-chart.js), built into the binary.
#include <string_view>

namespace crest::scope {

struct Asset {
  std::string_view path;  // as requested: "/", "/scope.js", "/chart.min.js"
  std::string_view mime;
  std::string_view body;
};

// The asset at path, or nullptr.
const Asset* FindAsset(std::string_view path);

}  // namespace crest::scope
