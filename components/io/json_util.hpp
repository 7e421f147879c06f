#pragma once
// JSON conversions for the crone types, with validation on the way in.

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "crone/core/frequency_data.hpp"
#include "crone/core/zpk.hpp"

namespace crest::io {

// Parses JSON text strictly: a syntax error, arrays and objects nested deeper than kMaxJsonDepth,
// or a key that appears twice in one object (which nlohmann would silently resolve to one value),
// is InvalidSpec "<source>: ..." naming the key's path ("controller.sections[2].a").
nlohmann::json ParseJson(const std::string& text, const std::string& source);

// How deep a crest JSON text may nest its arrays and objects (a controller file nests 5): deeper
// is refused before it is parsed, since printing or converting such a value recurses once a level
// and 2000 levels overflow a small thread stack (the scope's, issue 35).
inline constexpr size_t kMaxJsonDepth = 64;
// The deepest nesting of arrays and objects in text, strings skipped (counting stops past limit:
// at most limit + 1 is returned). Malformed text is counted as far as it goes.
size_t JsonNestingDepth(std::string_view text, size_t limit = kMaxJsonDepth);

nlohmann::json MatrixToJson(const Eigen::MatrixXd& m);
// Rows of numbers; throws InvalidSpec "<where>: ..." when ragged, not numbers or not finite.
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& where);
Eigen::MatrixXd MatrixFromRows(const std::vector<std::vector<double>>& rows,
                               const std::string& where);

// {"gain": k, "zeros_rad_s": [[re, im], ...], "poles_rad_s": [[re, im], ...]}
nlohmann::json ZpkToJson(const crone::Zpk& zpk);
nlohmann::json ComplexToJson(const crone::Complex& c);
// The inverse of ZpkToJson (plus "delay_s" when present); throws InvalidSpec "<where>: ...".
crone::Zpk ZpkFromJson(const nlohmann::json& j, const std::string& where);

// {"omega_rad_s": [...], "magnitude": [...], "phase_rad": [...]}: a measured response with its
// phase as unwrapped (whole turns resolved), so that it reads back to the same response.
nlohmann::json FrequencyDataToJson(const crone::FrequencyData& data);
// The inverse; throws InvalidSpec "<where>: ..." for ragged lists, entries that are not finite
// numbers, or data FrequencyData refuses.
crone::FrequencyData FrequencyDataFromJson(const nlohmann::json& j, const std::string& where);

// A finite number at key of an object; throws InvalidSpec "<where>.key ..." otherwise.
double JsonNumber(const nlohmann::json& object, const std::string& key, const std::string& where);

}  // namespace crest::io
