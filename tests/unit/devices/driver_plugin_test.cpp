// Driver libraries (devices/driver_plugin.hpp): a good one is loaded once and its devices are made
// from parameter files with strict options; a library for another ABI version, a library that is
// not a crest driver and a missing file are refused, each naming what is wrong.
#include "devices/driver_plugin.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "common/errors.hpp"
#include "common/version.hpp"

namespace crest::components {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "no error";
}

fs::path Params(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() /
                     ("crest_driver_plugin_test_" + std::to_string(getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(DriverPlugin, AGoodLibraryRegistersItsDevicesOnceAndTheyReadTheirOptions) {
  const std::vector<std::string> names = LoadDriverLibrary(CREST_TEST_DRIVER);
  EXPECT_EQ(names, (std::vector<std::string>{"test_clocked_encoder", "test_clocked_dac",
                                             "test_plugin_encoder", "test_plugin_dac"}));
  EXPECT_EQ(LoadDriverLibrary(CREST_TEST_DRIVER), names);  // once per process
  const fs::path file =
      Params("good.yaml", std::string("driver: { library: ") + CREST_TEST_DRIVER +
                              ", name: test_plugin_encoder, options: { counts: 42 } }\n");
  const EncoderParams p = LoadEncoderParams(file);
  ASSERT_TRUE(p.driver);
  EXPECT_EQ(p.device, "test_plugin_encoder");
  auto device = CreateEncoderDevice(p, file);
  EncoderSample s;
  ASSERT_TRUE(device->Read(s));
  EXPECT_EQ(s.counts, 42);
  const fs::path dac = Params("dac.yaml", std::string("driver: { library: ") + CREST_TEST_DRIVER +
                                              ", name: test_plugin_dac }\n");
  EXPECT_NE(CreateActuatorDevice(LoadActuatorParams(dac), dac), nullptr);
}

TEST(DriverPlugin, AnOptionTheDriverDoesNotReadIsAnErrorNamingFileAndKey) {
  const fs::path file = Params(
      "typo.yaml", std::string("driver:\n  library: ") + CREST_TEST_DRIVER +
                       "\n  name: test_plugin_encoder\n  options: { counts: 1, cuonts: 2 }\n");
  const std::string e = ErrorOf([&] { CreateEncoderDevice(LoadEncoderParams(file), file); });
  EXPECT_NE(e.find("unknown key driver.options.cuonts"), std::string::npos) << e;
  EXPECT_NE(e.find(file.string() + ":4"), std::string::npos) << e;
}

TEST(DriverPlugin, ALibraryBuiltForAnotherAbiVersionIsRefusedNamingBoth) {
  const std::string e = ErrorOf([] { LoadDriverLibrary(CREST_TEST_WRONG_ABI_DRIVER); });
  EXPECT_NE(e.find("built for crest driver ABI version 99"), std::string::npos) << e;
  EXPECT_NE(e.find("this crest (" + std::string(kVersion) + ") has driver ABI version " +
                   std::to_string(kDriverAbiVersion)),
            std::string::npos)
      << e;
}

TEST(DriverPlugin, ALibraryThatIsNoDriverAndAMissingFileAreRefused) {
  const std::string not_driver = ErrorOf([] { LoadDriverLibrary(CREST_TEST_NOT_A_DRIVER); });
  EXPECT_NE(not_driver.find("is not a crest driver library"), std::string::npos) << not_driver;
  const std::string missing = ErrorOf([] { LoadDriverLibrary("/nonexistent/libstage.so"); });
  EXPECT_NE(missing.find("driver library /nonexistent/libstage.so does not exist"),
            std::string::npos)
      << missing;
  const fs::path both = Params("both.yaml", "device: sim\ndriver: { library: x.so, name: y }\n");
  const std::string e = ErrorOf([&] { LoadEncoderParams(both); });
  EXPECT_NE(e.find("give device or driver, not both"), std::string::npos) << e;
}

}  // namespace
}  // namespace crest::components
