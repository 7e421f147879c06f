#pragma once
// Strict YAML parameter loading: every key of a mapping must be known, every number finite.
//
// Errors are InvalidSpec with messages of the form "paper.yaml:12: reset.gamma = 1.2 outside
// [0, 1]": file, line, full key path, value and what is wrong.

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/text_file.hpp"  // ReadTextFile, for every loader of this folder

namespace crest::io {

// Line numbers (1-based) of every key read, by full path ("design.crossover_hz"), so that errors
// found after loading can still point into the file.
class KeyLines {
 public:
  void Set(const std::string& key, int line) { lines_[key] = line; }
  // The line of key, or of its closest parent that was read; 0 when unknown.
  int Find(const std::string& key) const;

 private:
  std::map<std::string, int> lines_;
};

// Where a document came from: its name in messages and the key lines collected while reading it.
struct Source {
  std::string name;  // file path as given by the user
  std::shared_ptr<KeyLines> lines = std::make_shared<KeyLines>();

  // "name:line: message" for a key (line omitted when unknown).
  std::string Locate(const std::string& key, const std::string& message) const;
};

// Parses YAML text; a syntax error becomes InvalidSpec "name:line: ...". The root must be a map.
YAML::Node ParseYaml(const std::string& text, const Source& source);
// Reads and parses a file; a missing or unreadable file is InvalidSpec naming it.
YAML::Node LoadYamlFile(const std::filesystem::path& path, const Source& source);

// A view of one YAML mapping that records which keys were read. Finish() throws for any key that
// was not: a typo is never silently ignored.
class StrictMap {
 public:
  StrictMap(YAML::Node node, std::string path, Source source);

  bool Has(const std::string& key) const;

  double Number(const std::string& key);
  double Number(const std::string& key, double fallback);
  std::optional<double> OptionalNumber(const std::string& key);
  int Integer(const std::string& key);
  int Integer(const std::string& key, int fallback);
  bool Boolean(const std::string& key, bool fallback);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& fallback);
  std::vector<double> Numbers(const std::string& key);
  std::vector<std::string> Strings(const std::string& key);
  // The keys of this map, in file order.
  std::vector<std::string> Keys() const;
  // A list of rows of numbers (a matrix); rows may differ in length, the caller checks.
  std::vector<std::vector<double>> Rows(const std::string& key);

  StrictMap Map(const std::string& key);
  std::optional<StrictMap> OptionalMap(const std::string& key);

  // Throws for every key not read, naming the first one.
  void Finish() const;

  // Full path of a key of this map ("design.crossover_hz").
  std::string PathOf(const std::string& key) const;
  const Source& source() const { return source_; }
  const YAML::Node& node() const { return node_; }
  // "file:line: message" for a key of this map.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

 private:
  YAML::Node Get(const std::string& key);
  double ToNumber(const YAML::Node& node, const std::string& key) const;

  YAML::Node node_;
  std::string path_;
  Source source_;
  std::vector<std::string> read_;
};

// Runs fn (a validation that may throw InvalidSpec with a key) and adds the file and line of the
// key to the message of anything it throws.
template <typename F>
auto WithSource(const Source& source, F&& fn) -> decltype(fn());

// Opens a parameter file as a strict root map and returns read(root): unknown keys are errors.
template <typename F>
auto LoadParamsFile(const std::filesystem::path& file, F&& read) {
  Source source{file.string()};
  StrictMap root(LoadYamlFile(file, source), "", source);
  auto params = read(root);
  root.Finish();
  return params;
}

// Fails key of m with "<path of key> <message>" unless ok.
inline void Require(StrictMap& m, const std::string& key, bool ok, const std::string& message) {
  if (!ok) m.Fail(key, m.PathOf(key) + " " + message);
}

// A path written in a parameter file: relative ones are relative to that file's folder.
inline std::filesystem::path PathRelativeTo(const std::filesystem::path& file,
                                            const std::string& path) {
  std::filesystem::path p(path);
  return p.is_relative() ? file.parent_path() / p : p;
}

// "file:line: key" for a key (full path, "disturbance.bias") of a YAML file read before, for the
// checks that compare files after they were loaded; "file: key" when the line cannot be found.
std::string LocateKey(const std::filesystem::path& file, const std::string& key);

// Writes content to path through a temporary file in the same folder and a rename, so that a
// failure never leaves a partial file. Creates the parent folder. Throws InvalidSpec naming the
// path on failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// Creates path with content only if no file is there yet (O_EXCL: of two starts at the same moment
// one wins): false when one already is. A folder's claim by a run (launch.json, process-P.json).
// Throws InvalidSpec naming the path when it cannot be created or written.
bool CreateNewFile(const std::filesystem::path& path, const std::string& content);

}  // namespace crest::io

#include "io/strict_yaml_inl.hpp"
