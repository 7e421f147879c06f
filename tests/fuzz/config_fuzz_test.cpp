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

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <regex>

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

}  // namespace
