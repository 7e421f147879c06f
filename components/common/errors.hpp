#pragma once
// Error types shared by every crest module.
//
// Bad input is reported by throwing InvalidSpec whose message names the value, the key and where it
// came from (file, line, or the API argument). Numerical outcomes (an infeasible LMI, a crossover
// that does not exist) are results, not exceptions.

#include <stdexcept>
#include <string>

namespace crest {

// A parameter, file or argument that cannot be used as given. When the problem belongs to one
// configuration key, key() names it (e.g. "reset.gamma") so that a file loader can add the file
// name and line.
class InvalidSpec : public std::invalid_argument {
 public:
  explicit InvalidSpec(const std::string& what) : std::invalid_argument(what) {}
  InvalidSpec(std::string key, const std::string& what)
      : std::invalid_argument(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// A computation that cannot proceed for numerical reasons (singular matrix, non-finite result).
class NumericalError : public std::runtime_error {
 public:
  explicit NumericalError(const std::string& what) : std::runtime_error(what) {}
};

// A controller without a stability certificate was asked to run (and the caller did not allow it):
// nothing ran.
class NotCertified : public std::runtime_error {
 public:
  explicit NotCertified(const std::string& what) : std::runtime_error(what) {}
};

// Measured data that fail their quality checks: nothing trustworthy to use (the measured data
// themselves are kept). The command line answers exit 3, as for an uncertified controller.
class BadData : public std::runtime_error {
 public:
  explicit BadData(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace crest
