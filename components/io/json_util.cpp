#include "io/json_util.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/text_file.hpp"

namespace crest::io {

size_t JsonNestingDepth(std::string_view text, size_t limit) {
  size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

nlohmann::json ParseJson(const std::string& raw, const std::string& source) {
  const std::string text = NormalizedText(raw, source);
  if (JsonNestingDepth(text) > kMaxJsonDepth)
    throw InvalidSpec(source + ": arrays and objects nested more than " +
                      std::to_string(kMaxJsonDepth) + " deep: not a crest file");
  using Event = nlohmann::json::parse_event_t;
  // Per open object or array: its path, and the keys seen (objects) or the next index (arrays).
  struct Level {
    std::string path;
    bool object;
    std::set<std::string> keys;
    size_t index = 0;
    std::string key;  // the key whose value comes next (objects)
  };
  std::vector<Level> levels;
  std::string duplicate;
  const auto child_path = [&]() -> std::string {
    if (levels.empty()) return "";
    const Level& l = levels.back();
    const std::string base = l.path;
    return l.object ? (base.empty() ? l.key : base + "." + l.key)
                    : base + "[" + std::to_string(l.index) + "]";
  };
  const auto after_value = [&] {
    if (!levels.empty() && !levels.back().object) ++levels.back().index;
  };
  const nlohmann::json::parser_callback_t check = [&](int, Event event, nlohmann::json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        levels.push_back({child_path(), event == Event::object_start, {}, 0, ""});
        break;
      case Event::object_end:
      case Event::array_end:
        if (!levels.empty()) levels.pop_back();
        after_value();
        break;
      case Event::key: {
        Level& l = levels.back();
        l.key = parsed.get<std::string>();
        if (!l.keys.insert(l.key).second && duplicate.empty()) duplicate = child_path();
        break;
      }
      case Event::value:
        after_value();
        break;
    }
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, check);
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidSpec(source + ": not valid JSON: " + e.what());
  }
  if (!duplicate.empty()) {
    throw InvalidSpec(source + ": key " + duplicate +
                      " appears twice in its object: which value is meant? remove one");
  }
  return j;
}

nlohmann::json MatrixToJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

Eigen::MatrixXd MatrixFromRows(const std::vector<std::vector<double>>& rows,
                               const std::string& where) {
  const size_t cols = rows.empty() ? 0 : rows.front().size();
  Eigen::MatrixXd m(rows.size(), cols);
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != cols) {
      throw InvalidSpec(where + ": row " + std::to_string(i) + " has " +
                        std::to_string(rows[i].size()) + " entries, row 0 has " +
                        std::to_string(cols) + " (rows must have equal length)");
    }
    for (size_t j = 0; j < cols; ++j) {
      if (!std::isfinite(rows[i][j])) {
        throw InvalidSpec(where + ": entry (" + std::to_string(i) + ", " + std::to_string(j) +
                          ") is not a finite number");
      }
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    }
  }
  return m;
}

Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) throw InvalidSpec(where + " must be a list of rows");
  std::vector<std::vector<double>> rows;
  for (const auto& row : j) {
    if (!row.is_array()) throw InvalidSpec(where + " must be a list of rows");
    std::vector<double> r;
    for (const auto& v : row) {
      if (!v.is_number()) throw InvalidSpec(where + ": entry '" + v.dump() + "' is not a number");
      r.push_back(v.get<double>());
    }
    rows.push_back(std::move(r));
  }
  return MatrixFromRows(rows, where);
}

nlohmann::json ComplexToJson(const crone::Complex& c) { return {c.real(), c.imag()}; }

nlohmann::json ZpkToJson(const crone::Zpk& zpk) {
  nlohmann::json zeros = nlohmann::json::array(), poles = nlohmann::json::array();
  for (const auto& z : zpk.zeros()) zeros.push_back(ComplexToJson(z));
  for (const auto& p : zpk.poles()) poles.push_back(ComplexToJson(p));
  return {{"gain", zpk.gain()}, {"zeros_rad_s", zeros}, {"poles_rad_s", poles}};
}

crone::Zpk ZpkFromJson(const nlohmann::json& j, const std::string& where) {
  auto roots = [&](const char* key) {
    std::vector<crone::Complex> out;
    if (!j.contains(key) || !j[key].is_array()) throw InvalidSpec(where + ": missing list " + key);
    for (const auto& r : j[key]) {
      if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number())
        throw InvalidSpec(where + ": " + key + " entries must be [re, im]");
      out.emplace_back(r[0].get<double>(), r[1].get<double>());
    }
    return out;
  };
  try {
    return crone::Zpk(JsonNumber(j, "gain", where), roots("zeros_rad_s"), roots("poles_rad_s"),
                      j.contains("delay_s") ? JsonNumber(j, "delay_s", where) : 0.0);
  } catch (const InvalidSpec& e) {
    const std::string what = e.what();
    if (what.rfind(where, 0) == 0) throw;
    throw InvalidSpec(where + ": " + what);
  }
}

nlohmann::json FrequencyDataToJson(const crone::FrequencyData& data) {
  nlohmann::json magnitude = nlohmann::json::array(), phase = nlohmann::json::array();
  for (size_t i = 0; i < data.omega_rad_s().size(); ++i) {
    magnitude.push_back(std::abs(data.values()[i]));
    phase.push_back(data.PhaseRad(data.omega_rad_s()[i]));  // at a grid point: the point's own
  }
  return {{"omega_rad_s", data.omega_rad_s()}, {"magnitude", magnitude}, {"phase_rad", phase}};
}

crone::FrequencyData FrequencyDataFromJson(const nlohmann::json& j, const std::string& where) {
  auto numbers = [&](const char* key) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array())
      throw InvalidSpec(where + ": missing list " + key);
    std::vector<double> out;
    for (const auto& v : j[key]) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw InvalidSpec(where + "." + key + "[" + std::to_string(out.size()) + "] = " + v.dump() +
                          " is not a finite number");
      out.push_back(v.get<double>());
    }
    return out;
  };
  const std::vector<double> w = numbers("omega_rad_s"), m = numbers("magnitude"),
                            phase = numbers("phase_rad");
  if (m.size() != w.size() || phase.size() != w.size())
    throw InvalidSpec(where + ": omega_rad_s, magnitude and phase_rad have " +
                      std::to_string(w.size()) + ", " + std::to_string(m.size()) + " and " +
                      std::to_string(phase.size()) + " entries; one of each per frequency");
  std::vector<crone::Complex> values;
  for (size_t i = 0; i < w.size(); ++i) {
    if (!(m[i] > 0.0))
      throw InvalidSpec(where + ".magnitude[" + std::to_string(i) + "] = " + FormatNumber(m[i]) +
                        " must be positive");
    values.push_back(std::polar(m[i], phase[i]));
  }
  // The integrator line nearest the first phase resolves its turn back to that phase.
  const int k = phase.empty() ? 0
                              : static_cast<int>(std::clamp<long>(
                                    std::lround(-phase.front() / (crone::kPi / 2.0)), 0, 4));
  try {
    return crone::FrequencyData(w, values, k);
  } catch (const InvalidSpec& e) {
    throw InvalidSpec(where + ": " + e.what());
  }
}

double JsonNumber(const nlohmann::json& object, const std::string& key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw InvalidSpec(where + ": missing key " + key);
  }
  const auto& v = object.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>())) {
    throw InvalidSpec(where + ": " + key + " = " + v.dump() + " is not a finite number");
  }
  return v.get<double>();
}

}  // namespace crest::io
