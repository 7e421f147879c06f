#include "encoder_acquisition/encoder_params.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/driver_spec.hpp"
#include "io/strict_yaml.hpp"

namespace crest::components {

using io::StrictMap;

EncoderParams LoadEncoderParams(const std::filesystem::path& file) {
  return io::LoadParamsFile(file, [&](StrictMap& m) {
    EncoderParams p;
    p.driver = io::ReadDevice(m, file, &p.device);
    p.resolution_m = m.Number("resolution_m", p.resolution_m);
    io::Require(m, "resolution_m", p.resolution_m > 0.0, "must be positive");
    p.offset_m = m.Number("offset_m", p.offset_m);
    p.direction = m.Integer("direction", p.direction);
    io::Require(m, "direction", p.direction == 1 || p.direction == -1, "must be 1 or -1");
    return p;
  });
}

}  // namespace crest::components
