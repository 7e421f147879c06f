// crest process DEPLOY --process NAME ...: one process of a deployment (what crest launch starts).
#include "catalog/catalog.hpp"
#include "crest/cli.hpp"
#include "registry/registry.hpp"
#include "runtime/host.hpp"
#include "runtime/status_seal.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::cli {

void AddProcessCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<runtime::ProcessOptions>();
  auto deploy = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("process", "(internal) run one process of a deployment");
  cmd->group("");
  cmd->add_option("deploy", *deploy)->required();
  cmd->add_option("--process", o->process)->required();
  cmd->add_option("--domain", o->domain)->check(Within(0, kMaxDomainId));
  cmd->add_option("--bus", o->bus);
  cmd->add_option("--run-id", o->run_id)->envname(runtime::kRunIdVariable);
  cmd->add_option("--params", o->params);
  cmd->add_option("--rate-hz", o->rate_hz);
  cmd->add_option("--security", o->security);
  cmd->add_option("--duration-s", o->duration_s)->check(Positive(kMaxRunS));
  cmd->add_option("--run-dir", o->run_dir);
  cmd->add_flag("--allow-uncertified", o->allow_uncertified);
  cmd->add_flag("--expect-config", o->expect_config);
  cmd->add_flag("--with-launcher", o->with_launcher);
  cmd->add_flag("--exit-when-finished", o->exit_when_finished);
  cmd->callback([o, deploy, exit_code] {
    o->deploy = *deploy;
    *exit_code = runtime::RunProcess(*o, components::CrestCatalog(), components::CreateComponent);
  });
}

}  // namespace crest::cli
