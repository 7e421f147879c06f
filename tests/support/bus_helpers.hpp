#pragma once
// Helpers for transport tests: loopback-only bus options, waiting for discovery, sample messages
// with every field set.

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "transport/bus.hpp"

namespace crest::test {

// A bus on loopback only (no multicast, peer 127.0.0.1) in the given domain.
inline transport::BusOptions LoopbackOptions(const std::string& backend, int domain,
                                             transport::Mode mode = transport::Mode::kLockstep) {
  transport::BusOptions o;
  o.backend = backend;
  o.domain_id = domain;
  o.mode = mode;
  o.participant_name = "crest-test";
  o.network.interface = "127.0.0.1";
  o.network.peers = {"127.0.0.1"};
  o.network.multicast = false;
  o.network.shared_memory = false;
  return o;
}

// Polls until predicate holds or timeout passes.
inline bool WaitUntil(const std::function<bool()>& predicate,
                      std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return predicate();
}

// A message with every field set to a value derived from seed and the field's position, so that
// a field dropped or swapped on the way shows up in a comparison.
template <typename T>
T FilledMessage(uint64_t seed);

}  // namespace crest::test

#include "support/bus_helpers_inl.hpp"
