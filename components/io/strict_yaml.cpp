#include "io/strict_yaml.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "common/errors.hpp"
#include "common/text_file.hpp"

namespace crest::io {

int KeyLines::Find(const std::string& key) const {
  std::string k = key;
  while (!k.empty()) {
    auto it = lines_.find(k);
    if (it != lines_.end()) return it->second;
    // Parent of "a.b[2]" is "a.b", of "a.b" is "a".
    const auto cut = k.find_last_of(".[");
    if (cut == std::string::npos) break;
    k.resize(cut);
  }
  return 0;
}

std::string Source::Locate(const std::string& key, const std::string& message) const {
  const int line = key.empty() ? 0 : lines->Find(key);
  std::ostringstream out;
  out << name;
  if (line > 0) out << ":" << line;
  out << ": " << message;
  return out.str();
}

namespace {

constexpr int kMaxDepth = 64;  // far beyond any crest file; a deeper document is refused
// Values a document may stand for with its aliases expanded: a deploy file has about 300.
constexpr double kMaxExpandedNodes = 100000;

int LineOf(const YAML::Node& node) { return node.Mark().line + 1; }

// Every mapping of the document: plain string keys, each once; nesting bounded. A duplicate would
// otherwise keep one of its values silently, a complex key could not be named in an error.
void CheckStructure(const YAML::Node& node, const Source& source, const std::string& path,
                    int depth) {
  const auto fail = [&](const YAML::Node& at, const std::string& message) {
    throw InvalidSpec(source.name + ":" + std::to_string(LineOf(at)) + ": " + message);
  };
  if (depth > kMaxDepth)
    fail(node, (path.empty() ? "the document" : path) + " is nested deeper than " +
                   std::to_string(kMaxDepth) + " levels");
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i)
      CheckStructure(node[i], source, path + "[" + std::to_string(i) + "]", depth + 1);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> seen;  // key -> its line
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      fail(kv.first, "a key of " + (path.empty() ? std::string("the document") : path) + " is a " +
                         (kv.first.IsMap() ? "mapping" : "list") + ": keys must be plain strings");
    }
    const std::string key = kv.first.Scalar();
    const std::string full = path.empty() ? key : path + "." + key;
    if (const auto [it, fresh] = seen.emplace(key, LineOf(kv.first)); !fresh) {
      fail(kv.first, "key " + full + " appears twice (lines " + std::to_string(it->second) +
                         " and " + std::to_string(LineOf(kv.first)) +
                         "): which value is meant? remove one");
    }
    CheckStructure(kv.second, source, full, depth + 1);
  }
}

// The line of a second document's start ("---" after content, or content after "..."), else 0.
// At column 0 these markers cannot be inside a block scalar, whose lines are indented.
int SecondDocumentLine(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  bool content = false, ended = false;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto marker = [&](const char* m) {
      return line.rfind(m, 0) == 0 &&
             (line.size() == 3 || std::isspace(static_cast<unsigned char>(line[3])));
    };
    const size_t first = line.find_first_not_of(" \t\r");
    const bool blank = first == std::string::npos || line[first] == '#';
    if (marker("---")) {
      if (content || ended) return n;
      continue;
    }
    if (marker("...")) {
      ended = true;
      continue;
    }
    if (line.rfind('%', 0) == 0 && !content) continue;  // a directive
    if (blank) continue;
    if (ended) return n;
    content = true;
  }
  return 0;
}

// How many nodes a document stands for once its aliases are expanded: a 1 KB file of nine
// anchors each aliased nine times by the next ("billion laughs") stands for 9^9 strings, which
// walking the tree (the structure check, a copy) would take minutes over. Counted from the parser's
// events, an alias adding the size of what its anchor named, so the count itself is linear.
class ExpandedSize : public YAML::EventHandler {
 public:
  explicit ExpandedSize(double limit) : limit_(limit) {}

  // The line where the document first went past the limit, else 0.
  int line_past_limit() const { return line_past_limit_; }

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { Leaf(mark, anchor); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string&) override {
    Leaf(mark, anchor);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = sizes_.find(anchor);
    Count(it == sizes_.end() ? 1.0 : it->second, mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Start(mark, anchor);
  }
  void OnSequenceEnd() override { End(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Start(mark, anchor);
  }
  void OnMapEnd() override { End(); }

 private:
  struct Open {
    YAML::anchor_t anchor;
    double count_at_start;
  };
  void Leaf(const YAML::Mark& mark, YAML::anchor_t anchor) {
    if (anchor) sizes_[anchor] = 1.0;
    Count(1.0, mark);
  }
  void Start(const YAML::Mark& mark, YAML::anchor_t anchor) {
    open_.push_back({anchor, count_});
    Count(1.0, mark);
  }
  void End() {
    if (open_.empty()) return;
    const Open o = open_.back();
    open_.pop_back();
    if (o.anchor) sizes_[o.anchor] = count_ - o.count_at_start;
  }
  void Count(double n, const YAML::Mark& mark) {
    count_ += n;
    if (count_ > limit_ && line_past_limit_ == 0) line_past_limit_ = mark.line + 1;
  }

  double limit_, count_ = 0.0;
  std::vector<Open> open_;
  std::map<YAML::anchor_t, double> sizes_;
  int line_past_limit_ = 0;
};

}  // namespace

YAML::Node ParseYaml(const std::string& raw, const Source& source) {
  const std::string text = NormalizedText(raw, source.name);
  if (const size_t nul = text.find('\0'); nul != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(nul), '\n');
    throw InvalidSpec(
        source.name + ":" + std::to_string(line) +
        ": a NUL byte: the file is not YAML text (UTF-16 without a byte-order mark?)");
  }
  if (const int line = SecondDocumentLine(text); line > 0) {
    throw InvalidSpec(source.name + ":" + std::to_string(line) +
                      ": a second YAML document: a crest file holds one");
  }
  YAML::Node root;
  try {
    std::istringstream events(text);
    ExpandedSize size(kMaxExpandedNodes);
    YAML::Parser(events).HandleNextDocument(size);
    if (size.line_past_limit() > 0) {
      throw InvalidSpec(source.name + ":" + std::to_string(size.line_past_limit()) +
                        ": through its aliases (*name) the document stands for more than " +
                        std::to_string(static_cast<long>(kMaxExpandedNodes)) +
                        " values: write the values out, or alias less");
    }
    root = YAML::Load(text);  // not LoadAll: yaml-cpp 0.7's loops forever on some inputs (",")
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << source.name << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw InvalidSpec(msg.str());
  }
  if (!root.IsMap()) throw InvalidSpec(source.name + ": the document must be a mapping of keys");
  CheckStructure(root, source, "", 0);
  return root;
}

std::string LocateKey(const std::filesystem::path& file, const std::string& key) {
  int line = 0;
  try {
    YAML::Node node = LoadYamlFile(file, Source{file.string()});
    std::istringstream parts(key);
    for (std::string part; std::getline(parts, part, '.');) {
      line = 0;
      if (!node.IsMap()) break;
      for (const auto& kv : node) {
        if (kv.first.IsScalar() && kv.first.Scalar() == part) {
          line = LineOf(kv.first);
          node = kv.second;
          break;
        }
      }
      if (line == 0) break;
    }
  } catch (const std::exception&) {
    line = 0;  // the file was read once already; whatever happened, the message names it
  }
  return file.string() + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key;
}

YAML::Node LoadYamlFile(const std::filesystem::path& path, const Source& source) {
  return ParseYaml(ReadTextFile(path), source);
}

StrictMap::StrictMap(YAML::Node node, std::string path, Source source)
    : node_(std::move(node)), path_(std::move(path)), source_(std::move(source)) {
  if (!node_.IsMap()) {
    std::ostringstream msg;
    msg << (path_.empty() ? std::string("document") : path_) << " must be a mapping of keys";
    throw InvalidSpec(source_.Locate(path_, msg.str()));
  }
  for (const auto& kv : node_) {
    source_.lines->Set(PathOf(kv.first.as<std::string>()), kv.first.Mark().line + 1);
  }
}

std::string StrictMap::PathOf(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void StrictMap::Fail(const std::string& key, const std::string& message) const {
  throw InvalidSpec(PathOf(key), source_.Locate(PathOf(key), message));
}

bool StrictMap::Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node StrictMap::Get(const std::string& key) {
  YAML::Node value = node_[key];
  if (!value) {
    std::ostringstream msg;
    msg << "missing key " << PathOf(key);
    throw InvalidSpec(PathOf(key), source_.Locate(path_, msg.str()));
  }
  read_.push_back(key);
  return value;
}

double StrictMap::ToNumber(const YAML::Node& node, const std::string& key) const {
  double value = 0.0;
  bool ok = node.IsScalar();
  if (ok) {
    try {
      value = node.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) Fail(key, PathOf(key) + " = '" + YAML::Dump(node) + "' is not a number");
  if (!std::isfinite(value))
    Fail(key, PathOf(key) + " = " + node.Scalar() + " is not a finite number");
  return value;
}

double StrictMap::Number(const std::string& key) { return ToNumber(Get(key), key); }

double StrictMap::Number(const std::string& key, double fallback) {
  return Has(key) ? Number(key) : fallback;
}

std::optional<double> StrictMap::OptionalNumber(const std::string& key) {
  if (!Has(key) || Get(key).IsNull()) return std::nullopt;
  return Number(key);
}

int StrictMap::Integer(const std::string& key) {
  const YAML::Node node = Get(key);
  try {
    if (node.IsScalar()) return node.as<int>();
  } catch (const YAML::Exception&) {
  }
  Fail(key, PathOf(key) + " = '" + YAML::Dump(node) + "' is not an integer");
}

int StrictMap::Integer(const std::string& key, int fallback) {
  return Has(key) ? Integer(key) : fallback;
}

bool StrictMap::Boolean(const std::string& key, bool fallback) {
  if (!Has(key)) return fallback;
  const YAML::Node node = Get(key);
  try {
    if (node.IsScalar()) return node.as<bool>();
  } catch (const YAML::Exception&) {
  }
  Fail(key, PathOf(key) + " = '" + YAML::Dump(node) + "' is not true or false");
}

std::string StrictMap::String(const std::string& key) {
  const YAML::Node node = Get(key);
  if (!node.IsScalar()) Fail(key, PathOf(key) + " must be a string");
  return node.Scalar();
}

std::string StrictMap::String(const std::string& key, const std::string& fallback) {
  return Has(key) ? String(key) : fallback;
}

std::vector<double> StrictMap::Numbers(const std::string& key) {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) Fail(key, PathOf(key) + " must be a list of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < node.size(); ++i) {
    out.push_back(ToNumber(node[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<std::string> StrictMap::Strings(const std::string& key) {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) Fail(key, PathOf(key) + " must be a list of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < node.size(); ++i) {
    if (!node[i].IsScalar())
      Fail(key, PathOf(key) + "[" + std::to_string(i) + "] must be a string");
    out.push_back(node[i].Scalar());
  }
  return out;
}

std::vector<std::string> StrictMap::Keys() const {
  std::vector<std::string> keys;
  for (const auto& kv : node_) keys.push_back(kv.first.as<std::string>());
  return keys;
}

std::vector<std::vector<double>> StrictMap::Rows(const std::string& key) {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) Fail(key, PathOf(key) + " must be a list of rows");
  std::vector<std::vector<double>> rows;
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string row_key = key + "[" + std::to_string(i) + "]";
    if (!node[i].IsSequence()) Fail(key, PathOf(row_key) + " must be a list of numbers");
    std::vector<double> row;
    for (size_t j = 0; j < node[i].size(); ++j)
      row.push_back(ToNumber(node[i][j], row_key + "[" + std::to_string(j) + "]"));
    rows.push_back(std::move(row));
  }
  return rows;
}

StrictMap StrictMap::Map(const std::string& key) {
  return StrictMap(Get(key), PathOf(key), source_);
}

std::optional<StrictMap> StrictMap::OptionalMap(const std::string& key) {
  if (!Has(key)) return std::nullopt;
  return Map(key);
}

void StrictMap::Finish() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(read_.begin(), read_.end(), key) == read_.end()) {
      Fail(key, "unknown key " + PathOf(key));
    }
  }
}

bool CreateNewFile(const std::filesystem::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0 && errno == EEXIST) return false;
  if (fd < 0) throw InvalidSpec(path.string() + ": cannot be created: " + std::strerror(errno));
  const bool written =
      ::write(fd, content.data(), content.size()) == static_cast<ssize_t>(content.size());
  ::close(fd);
  if (!written) throw InvalidSpec(path.string() + ": cannot be written");
  return true;
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec)
    throw InvalidSpec(path.parent_path().string() + ": cannot create folder: " + ec.message());
  const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      throw InvalidSpec(path.string() + ": cannot be written");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InvalidSpec(path.string() + ": cannot be written: " + ec.message());
  }
}

}  // namespace crest::io
