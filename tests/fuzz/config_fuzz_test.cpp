// A seeded mutation loop over every file crest reads (deploy files, design configs, the five
// components' parameter files, study files, controller files): byte flips, inserted YAML
// punctuation, deleted and repeated spans, duplicated lines, numbers swapped for extremes
// (1e308, -1, nan, .inf, 0, 1e-320, 2^64), truncations. Each mutant is loaded by its loader; the
// only acceptable outcomes are success or one of crest's own errors (InvalidSpec: the value and
// where it came from; NumericalError: a computation that cannot proceed). Anything else (a crash
// ends the test binary, an uncaught std::bad_alloc, std::out_of_range, YAML::Exception, ...) is a
// failure that names the mutant, saved beside the seed's copy for replay.
//
// Bounded by iterations, not time: CREST_FUZZ_ITERATIONS (default 150 per seed) and
// CREST_FUZZ_SEED (default 1) make a longer or different run.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <regex>
#include <set>

#include "actuator_output/actuator_params.hpp"
#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "encoder_acquisition/encoder_params.hpp"
#include "frequency_identifier/identifier_params.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "plant_emulator/emulator_params.hpp"
#include "reset_controller/controller_params.hpp"
#include "runtime/deploy.hpp"
#include "studies/study.hpp"
#include "support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using namespace crest;

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

std::string Text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// One mutation of text, chosen by rng.
std::string Mutate(std::string text, std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  static const std::vector<std::string> kNumbers = {"1e308",      "-1",     "nan",
                                                    ".nan",       ".inf",   "-.inf",
                                                    "0",          "1e-320", "18446744073709551615",
                                                    "-0",         "1e12",   "99999999999",
                                                    "0x7fffffff", "[]",     "{}",
                                                    "~",          "\"\"",   "yes"};
  static const std::string kPunctuation = ":{}[],-#&*!|>'\"%@`?\n\t ";
  const size_t n = text.size();
  switch (rng() % 8) {
    case 0:  // flip a byte
      if (n) text[pick(n)] = static_cast<char>(rng() & 0xff);
      break;
    case 1:  // insert punctuation
      text.insert(pick(n + 1), 1, kPunctuation[pick(kPunctuation.size())]);
      break;
    case 2: {  // delete a span
      const size_t at = pick(n + 1), len = pick(16) + 1;
      text.erase(at, len);
      break;
    }
    case 3: {  // repeat a span
      const size_t at = pick(n + 1), len = pick(40) + 1;
      text.insert(at, text.substr(at, len));
      break;
    }
    case 4: {  // duplicate a line (duplicate keys)
      const size_t at = text.rfind('\n', pick(n + 1));
      const size_t start = at == std::string::npos ? 0 : at + 1;
      const size_t end = text.find('\n', start);
      text.insert(start,
                  text.substr(start, end == std::string::npos ? n - start : end - start + 1));
      break;
    }
    case 5: {  // a number for an extreme
      static const std::regex number("-?[0-9]+(\\.[0-9]+)?(e-?[0-9]+)?");
      std::vector<std::pair<size_t, size_t>> spans;
      for (auto it = std::sregex_iterator(text.begin(), text.end(), number);
           it != std::sregex_iterator(); ++it)
        spans.emplace_back(static_cast<size_t>(it->position()), static_cast<size_t>(it->length()));
      if (!spans.empty()) {
        const auto [at, len] = spans[pick(spans.size())];
        text.replace(at, len, kNumbers[pick(kNumbers.size())]);
      }
      break;
    }
    case 6:  // truncate
      text.resize(pick(n + 1));
      break;
    default:  // a second document, a NUL, or a deep nest
      text += std::vector<std::string>{"\n---\na: 1\n", std::string(1, '\0'),
                                       "x: " + std::string(200, '[')}[pick(3)];
  }
  return text;
}

struct Seed {
  fs::path file;
  std::function<void(const fs::path&)> load;
};

using Loader = std::function<void(const fs::path&)>;

// Every loader of a file crest reads, by name.
std::vector<std::pair<std::string, Loader>> Loaders() {
  const auto& catalog = components::CrestCatalog();
  return {
      {"deploy", [&](const fs::path& f) { runtime::LoadDeploy(f, catalog); }},
      {"design", [](const fs::path& f) { io::LoadDesignConfig(f); }},
      {"plant_emulator", [](const fs::path& f) { components::LoadEmulatorParams(f); }},
      {"encoder_acquisition", [](const fs::path& f) { components::LoadEncoderParams(f); }},
      {"actuator_output", [](const fs::path& f) { components::LoadActuatorParams(f); }},
      {"frequency_identifier", [](const fs::path& f) { components::LoadIdentifierParams(f); }},
      {"reset_controller", [](const fs::path& f) { components::LoadControllerParams(f, 20000.0); }},
      {"study", [](const fs::path& f) { studies::LoadStudyConfig(f); }},
      {"controller file", [](const fs::path& f) { io::LoadControllerFile(f); }},
  };
}

TEST(ConfigFuzz, NoMutantOfAnyFileCrashesOrThrowsAnythingButACrestError) {
  // A parser that runs away (yaml-cpp 0.7's LoadAll did on ",") meets std::bad_alloc at 4 GiB,
  // a failure named below, instead of the machine's out-of-memory killer.
  const rlimit cap{4ull << 30, 4ull << 30};
  ASSERT_EQ(setrlimit(RLIMIT_AS, &cap), 0);
  const fs::path src = CREST_SOURCE_DIR;
  const auto& catalog = components::CrestCatalog();
  auto deploy = [&](const fs::path& f) { runtime::LoadDeploy(f, catalog); };
  const std::vector<Seed> seeds = {
      {src / "deploy/local.yaml", deploy},
      {src / "deploy/local-realtime.yaml", deploy},
      {src / "deploy/lab-two-hosts.yaml", deploy},
      {src / "deploy/designs/paper_table1.yaml",
       [](const fs::path& f) { io::LoadDesignConfig(f); }},
      {src / "deploy/params/plant_emulator.yaml",
       [](const fs::path& f) { components::LoadEmulatorParams(f); }},
      {src / "deploy/params/encoder_acquisition.yaml",
       [](const fs::path& f) { components::LoadEncoderParams(f); }},
      {src / "deploy/params/hardware/encoder_acquisition.yaml",
       [](const fs::path& f) { components::LoadEncoderParams(f); }},
      {src / "deploy/params/actuator_output.yaml",
       [](const fs::path& f) { components::LoadActuatorParams(f); }},
      {src / "deploy/params/frequency_identifier.yaml",
       [](const fs::path& f) { components::LoadIdentifierParams(f); }},
      {src / "deploy/params/reset_controller.yaml",
       [](const fs::path& f) { components::LoadControllerParams(f, 20000.0); }},
      {src / "deploy/studies/paper.yaml", [](const fs::path& f) { studies::LoadStudyConfig(f); }},
  };
  const int iterations = EnvInt("CREST_FUZZ_ITERATIONS", 150);
  std::mt19937_64 rng(static_cast<uint64_t>(EnvInt("CREST_FUZZ_SEED", 1)));
  int loaded = 0, refused = 0, failures = 0;
  for (const Seed& seed : seeds) {
    const std::string original = Text(seed.file);
    ASSERT_FALSE(original.empty()) << seed.file;
    // The mutant sits beside the seed so that its relative paths resolve as the seed's do.
    const fs::path mutant = seed.file.parent_path() / (".fuzz-" + seed.file.filename().string());
    for (int i = 0; i < iterations; ++i) {
      std::string text = original;
      for (int m = 0, count = 1 + static_cast<int>(rng() % 3); m < count; ++m)
        text = Mutate(text, rng);
      std::ofstream(mutant, std::ios::binary | std::ios::trunc) << text;
      try {
        seed.load(mutant);
        ++loaded;
      } catch (const InvalidSpec&) {
        ++refused;
      } catch (const NumericalError&) {
        ++refused;
      } catch (const std::exception& e) {
        ++failures;
        const fs::path keep = crest::test::TempDir("fuzz") + "/" + std::to_string(i) + "-" +
                              seed.file.filename().string();
        fs::copy_file(mutant, keep, fs::copy_options::overwrite_existing);
        ADD_FAILURE() << seed.file.filename() << " mutant " << i << " (saved as " << keep
                      << ") threw " << typeid(e).name() << ": " << e.what();
      }
    }
    fs::remove(mutant);
  }
  std::cout << "config fuzz: " << seeds.size() << " seeds x " << iterations
            << " mutants: " << loaded << " loaded, " << refused << " refused with a crest error, "
            << failures << " other outcomes\n";
  EXPECT_GT(refused, 0);  // the mutations do reach the checks
}

// How one corpus case ended in its child process.
enum class Outcome { kLoaded, kRefused, kOther, kCrashed, kHung };

// Runs load(file) in a child process killed after limit_s (SIGALRM): a hang or a crash there is
// named here, not the end of the test binary.
Outcome InChild(const Loader& load, const fs::path& file, unsigned limit_s) {
  const pid_t pid = fork();
  if (pid == 0) {
    alarm(limit_s);
    int code = 3;
    try {
      load(file);
      code = 0;
    } catch (const InvalidSpec&) {
      code = 2;
    } catch (const NumericalError&) {
      code = 2;
    } catch (...) {
    }
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) return WTERMSIG(status) == SIGALRM ? Outcome::kHung : Outcome::kCrashed;
  switch (WEXITSTATUS(status)) {
    case 0:
      return Outcome::kLoaded;
    case 2:
      return Outcome::kRefused;
    default:
      return Outcome::kOther;
  }
}

TEST(ConfigCorpus, EveryCaseThatOnceHungOrCrashedIsAnsweredByEveryLoaderWithinItsLimit) {
  // The corpus files, and what no file in a repository can be: special files and big ones.
  std::vector<fs::path> cases;
  for (const auto& e : fs::directory_iterator(fs::path(CREST_SOURCE_DIR) / "tests/fuzz/corpus"))
    if (e.path().filename() != "README.md") cases.push_back(e.path());
  const std::string dir = crest::test::TempDir("corpus");
  ASSERT_EQ(mkfifo((dir + "/fifo.yaml").c_str(), 0600), 0);
  fs::create_symlink(dir + "/loop2.yaml", dir + "/loop1.yaml");
  fs::create_symlink(dir + "/loop1.yaml", dir + "/loop2.yaml");
  std::ofstream(dir + "/deep.yaml") << "x: " << std::string(100000, '[');
  std::ofstream(dir + "/deep.json") << std::string(100000, '[');
  {
    std::ofstream big(dir + "/big.yaml");  // one byte over the cap: refused unread
    big << "a: ";
    big << std::string(kMaxTextFileBytes - 3, '1') << "\n";
  }
  for (const char* f : {"/fifo.yaml", "/loop1.yaml", "/deep.yaml", "/deep.json", "/big.yaml"})
    cases.push_back(dir + f);
  cases.insert(cases.end(), {"/dev/zero", "/dev/urandom", "/dev/null", dir});
  std::sort(cases.begin(), cases.end());
  constexpr unsigned kLimitS = 10;  // each answer takes milliseconds; a hang took 35 s to forever
  int answered = 0;
  for (const fs::path& file : cases) {
    for (const auto& [name, load] : Loaders()) {
      const Outcome o = InChild(load, file, kLimitS);
      EXPECT_NE(o, Outcome::kHung)
          << name << " loader: " << file << " not answered in " << kLimitS << " s";
      EXPECT_NE(o, Outcome::kCrashed) << name << " loader crashed on " << file;
      EXPECT_NE(o, Outcome::kOther) << name << " loader threw a non-crest error on " << file;
      answered += o == Outcome::kLoaded || o == Outcome::kRefused;
    }
  }
  std::cout << "config corpus: " << cases.size() << " cases x " << Loaders().size() << " loaders, "
            << answered << " answered within " << kLimitS << " s each\n";
}

// What the corpus cases are refused with: named, with the line where one exists.
TEST(ConfigCorpus, EachCaseIsRefusedWithWhatIsWrongWithIt) {
  const fs::path corpus = fs::path(CREST_SOURCE_DIR) / "tests/fuzz/corpus";
  const auto refusal = [](const fs::path& f) -> std::string {
    try {
      io::LoadDesignConfig(f);
    } catch (const InvalidSpec& e) {
      return e.what();
    }
    return "loaded";
  };
  const auto has = [&](const char* file, const std::string& text) {
    const std::string what = refusal(corpus / file);
    EXPECT_NE(what.find(text), std::string::npos) << file << ": " << what;
  };
  has("billion-laughs.yaml",
      "billion-laughs.yaml:6: through its aliases (*name) the document stands for more than "
      "100000");
  has("utf16.yaml", "utf16.yaml:1: the file is UTF-16 text");
  has("latin1.yaml", "latin1.yaml:2:27: byte 0xB5 is not UTF-8");
  has("nul.yaml", "nul.yaml:2: a NUL byte");
  has("second-document.yaml", "second-document.yaml:2: a second YAML document");
  // A CR-only file reads as the lines it has: the design config's own check answers.
  has("cr-only.yaml", "cr-only.yaml: missing key plant");
  has("comma.yaml", "comma.yaml");
  // Aliases within the bound load as YAML (here refused only for what a design lacks).
  has("alias-of-a-map.yaml", "alias-of-a-map.yaml: missing key plant");
}

}  // namespace
