#include "encoder_acquisition/encoder_params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/limits.hpp"
#include "io/driver_spec.hpp"
#include "io/strict_yaml.hpp"

namespace crest::components {

using io::StrictMap;

EncoderParams LoadEncoderParams(const std::filesystem::path& file) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    EncoderParams p;
    p.driver = io::ReadDevice(m, file, &p.device);
    p.resolution_m = m.Number("resolution_m", p.resolution_m);
    // 1 pm to 1 cm a count: beyond either end a typo (1e-320 lost the feedback, issue 35).
    io::Require(m, "resolution_m",
                p.resolution_m >= kMinResolutionM && p.resolution_m <= kMaxResolutionM,
                "= " + FormatNumber(p.resolution_m) + " outside [1e-12, 0.01] m a count");
    p.offset_m = m.Number("offset_m", p.offset_m);
    p.direction = m.Integer("direction", p.direction);
    io::Require(m, "direction", p.direction == 1 || p.direction == -1, "must be 1 or -1");
    return p;
  });
}

}  // namespace crest::components
