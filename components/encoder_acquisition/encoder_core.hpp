#pragma once
// The encoder acquisition's I/O-free core: counts to metres.

#include <cstdint>

#include "encoder_acquisition/encoder_params.hpp"

namespace crest::components {

// Counts to metres: direction * counts * resolution - offset.
class EncoderCore {
 public:
  explicit EncoderCore(const EncoderParams& params) : params_(params) {}
  double Position(int64_t counts) const noexcept {
    return params_.direction * (static_cast<double>(counts) * params_.resolution_m) -
           params_.offset_m;
  }

 private:
  EncoderParams params_;
};

}  // namespace crest::components
