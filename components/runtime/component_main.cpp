#include "runtime/component_main.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "common/errors.hpp"
#include "common/version.hpp"
#include "runtime/host.hpp"

namespace crest::runtime {

int ComponentMain(const Catalog& catalog, const std::string& kind,
                  const std::function<std::unique_ptr<Component>()>& make, int argc, char** argv) {
  std::string exe = "crest-" + kind;
  std::replace(exe.begin(), exe.end(), '_', '-');
  CLI::App app{exe + ": the " + kind + " component as a process of its own", exe};
  app.set_version_flag("--version", exe + " " + kVersion);
  ProcessOptions o;
  std::string deploy;
  app.add_option("deploy", deploy, "deploy file naming the process that hosts " + kind)->required();
  app.add_option("--domain", o.domain, "DDS domain id (overrides the deploy file)");
  app.add_option("--bus", o.bus, "bus backend (overrides the deploy file)");
  app.add_option("--duration-s", o.duration_s, "run length in seconds (overrides the deploy file)");
  app.add_option("--run-dir", o.run_dir, "folder for the files components write");
  app.add_flag("--allow-uncertified", o.allow_uncertified,
               "run an uncertified controller (logged)");
  app.add_flag("--exit-when-finished", o.exit_when_finished,
               "exit after the last sample instead of waiting for SIGTERM");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  o.deploy = deploy;
  try {
    const DeploySpec spec = LoadDeploy(o.deploy, catalog);
    const ProcessSpec* p = spec.ProcessOf(kind);
    if (!p) throw InvalidSpec(deploy + ": no process runs " + kind);
    for (const std::string& other : p->components) {
      if (other != kind) {
        throw InvalidSpec(deploy + ": process " + p->name + " hosts " + other + " besides " + kind +
                          "; " + exe + " runs " + kind +
                          " alone (use crest process for a composed process)");
      }
    }
    o.process = p->name;
  } catch (const InvalidSpec& e) {
    std::fprintf(stderr, "%s: %s\n", exe.c_str(), e.what());
    return 2;
  }
  return RunProcess(o, catalog, [&](const std::string&) { return make(); });
}

}  // namespace crest::runtime
