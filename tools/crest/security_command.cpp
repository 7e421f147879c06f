// crest security init DEPLOY.yaml --out DIR: the DDS-Security files of a deployment (a CA, one
// identity and permissions per process and the operator's, both governance documents).
// crest security check DIR DEPLOY.yaml [--host H]: what is valid, what expires when, what does not
// match the deployment's wiring (with --host, only the identities host H needs: its processes' and
// the operator's, as a host's own folder holds). Exit 0 when every identity needed is valid and
// grants what its components use; 2 otherwise.
// crest security export DIR DEPLOY.yaml --host H --out HOSTDIR: exactly what host H needs, copied
// from a folder init made (the CA's certificate, the governance documents, the manifest, and the
// identities of its processes and the operator); nothing of another host's identities.
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "runtime/deploy.hpp"
#include "security/security.hpp"

namespace crest::cli {
namespace {

struct SecurityOptions {
  std::filesystem::path deploy, dir, ca_key, out;
  int days = 365;
  std::string domains;     // "A-B"; default: the deploy file's domain id
  std::string valid_from;  // "YYYY-MM-DD"; default: now
  std::string protection;  // check: default the deploy file's, else encrypt
  int domain = -1;         // check: default the deploy file's
  std::string host;        // check, export: one host's identities
  bool force = false, json = false;
};

std::pair<int, int> ParseDomains(const std::string& text, int fallback) {
  if (text.empty()) return {fallback, fallback};
  int a = -1, b = -1;
  char dash = 0, rest = 0;
  std::istringstream in(text);
  in >> a >> dash >> b;
  if (in.fail() || dash != '-' || (in >> rest) || a < 0 || b > kMaxDomainId || a > b)
    throw InvalidSpec("--domains " + text +
                      " must be A-B with 0 <= A <= B <= " + std::to_string(kMaxDomainId));
  return {a, b};
}

std::chrono::system_clock::time_point ParseDay(const std::string& text) {
  if (text.empty()) return std::chrono::system_clock::now();
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%d");
  if (in.fail()) throw InvalidSpec("--valid-from " + text + " must be YYYY-MM-DD");
  return std::chrono::system_clock::from_time_t(timegm(&tm));
}

int RunInit(const SecurityOptions& o) {
  const runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  security::InitOptions init;
  std::tie(init.domain_min, init.domain_max) = ParseDomains(o.domains, spec.domain_id);
  init.partition = spec.partition;
  init.valid_from = ParseDay(o.valid_from);
  init.days = o.days;
  init.deploy = o.deploy.string();
  init.force = o.force;
  init.ca_key = o.ca_key;
  const std::vector<security::Grant> grants = runtime::SecurityGrants(spec);
  security::Init(o.dir, grants, init);
  std::cout << "crest security init " << o.deploy.string() << ": " << o.dir.string()
            << " holds a CA, " << grants.size() << " identities (";
  for (size_t i = 0; i < grants.size(); ++i) std::cout << (i ? ", " : "") << grants[i].identity;
  std::cout << "), governance_encrypt.p7s and governance_sign.p7s, valid " << o.days
            << " days, domains " << init.domain_min << "-" << init.domain_max << ", partition "
            << init.partition << "\n"
            << "  the CA's key "
            << (o.ca_key.empty() ? std::string("was not kept (a new folder adds identities)")
                                 : "is in " + o.ca_key.string() + ": keep it off the hosts")
            << "\n"
            << "  deploy with security: { dir: " << o.dir.string()
            << ", protection: encrypt } in the deploy file, or crest launch --security "
            << o.dir.string() << "\n";
  return kOk;
}

// The grants host's part of spec needs: its processes' and the operator's (every host runs crest
// launch); all of them when host is empty.
std::vector<security::Grant> GrantsFor(const runtime::DeploySpec& spec, const std::string& host) {
  std::vector<security::Grant> grants = runtime::SecurityGrants(spec);
  if (host.empty()) return grants;
  const runtime::HostSpec* h = spec.FindHost(host);
  if (!h) {
    std::string names;
    for (const runtime::HostSpec& each : spec.hosts)
      names += (names.empty() ? "" : ", ") + each.name;
    throw InvalidSpec("--host " + host + ": no such host in " + spec.file.string() + " (it has " +
                      names + ")");
  }
  std::vector<security::Grant> mine;
  for (security::Grant& g : grants) {
    bool here = g.identity == security::kOperator;
    for (const runtime::ProcessSpec& p : h->processes) here = here || p.name == g.identity;
    if (here) mine.push_back(std::move(g));
  }
  return mine;
}

int RunExport(const SecurityOptions& o) {
  namespace fs = std::filesystem;
  const runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  const std::vector<security::Grant> grants = GrantsFor(spec, o.host);
  security::RefuseCaKeyIn(o.dir);
  std::error_code ec;
  if (fs::exists(o.out, ec) && !fs::is_empty(o.out, ec) && !o.force)
    throw InvalidSpec("--out " + o.out.string() +
                      ": the folder is not empty; it is kept (--force replaces its files)");
  std::vector<fs::path> files{"ca.pem", "manifest.json"};
  for (const char* protection : {"encrypt", "sign"})
    for (const char* ext : {".p7s", ".xml"})
      files.push_back(std::string("governance_") + protection + ext);
  for (const security::Grant& g : grants)
    for (const char* name : {"cert.pem", "key.pem", "permissions.p7s", "permissions.xml"})
      files.push_back(fs::path("identities") / g.identity / name);
  size_t copied = 0;
  for (const fs::path& f : files) {
    if (!fs::exists(o.dir / f, ec)) {
      if (f.extension() == ".xml" || f.filename() == "manifest.json") continue;  // optional
      throw InvalidSpec((o.dir / f).string() + ": missing (is " + o.dir.string() +
                        " a folder crest security init made for " + o.deploy.string() + "?)");
    }
    fs::create_directories((o.out / f).parent_path());
    fs::copy_file(o.dir / f, o.out / f, fs::copy_options::overwrite_existing);
    if (f.filename() == "key.pem")
      fs::permissions(o.out / f, fs::perms::owner_read | fs::perms::owner_write);
    ++copied;
  }
  std::cout << "crest security export " << o.dir.string() << " --host " << o.host << ": "
            << o.out.string() << " holds " << copied << " files: the CA's certificate, the "
            << "governance documents and the identities of ";
  for (size_t i = 0; i < grants.size(); ++i) std::cout << (i ? ", " : "") << grants[i].identity;
  std::cout << "\n  copy it to host " << o.host << " and check it there: crest security check "
            << o.out.string() << " " << o.deploy.string() << " --host " << o.host << "\n";
  return kOk;
}

int RunCheck(const SecurityOptions& o) {
  runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  security::Protection protection =
      spec.security ? spec.security->protection : security::Protection::kEncrypt;
  if (!o.protection.empty()) {
    const auto p = security::ParseProtection(o.protection);
    if (!p) throw InvalidSpec("--protection " + o.protection + " must be encrypt or sign");
    protection = *p;
  }
  const int domain = o.domain >= 0 ? o.domain : spec.domain_id;
  const security::CheckReport r =
      security::Check(o.dir, GrantsFor(spec, o.host), protection, domain);
  if (o.json) {
    nlohmann::json j = {{"ok", r.ok()},
                        {"ca_not_after", r.ca_not_after},
                        {"ca_key_in_folder", r.ca_key_in_folder},
                        {"warnings", r.warnings},
                        {"protection", security::ToString(protection)},
                        {"domain", domain},
                        {"identities", nlohmann::json::array()}};
    for (const auto& i : r.identities)
      j["identities"].push_back({{"identity", i.identity},
                                 {"valid", i.fault.empty()},
                                 {"fault", i.fault},
                                 {"not_after", i.not_after},
                                 {"missing", i.missing},
                                 {"extra", i.extra}});
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "crest security check " << o.dir.string() << " " << o.deploy.string()
              << (o.host.empty() ? "" : " --host " + o.host) << " ("
              << security::ToString(protection) << ", domain " << domain << ")\n"
              << "  CA valid until " << r.ca_not_after << "\n";
    if (!r.ca_key_in_folder.empty())
      std::cout << "  REFUSED: " << r.ca_key_in_folder
                << " is the CA's private key, in the folder every process reads: move it off "
                   "the hosts\n";
    for (const auto& i : r.identities) {
      std::cout << "  " << std::left << std::setw(12) << i.identity << " ";
      if (!i.fault.empty()) {
        std::cout << "INVALID: " << i.fault << "\n";
        continue;
      }
      std::cout << "valid until " << i.not_after;
      for (const auto& m : i.missing) std::cout << "; MISSING " << m;
      for (const auto& e : i.extra) std::cout << "; beyond the wiring: " << e;
      std::cout << "\n";
    }
    for (const std::string& w : r.warnings) std::cout << "  warning: " << w << "\n";
    std::cout << "  " << (r.ok() ? "ok" : "NOT OK") << "\n";
  }
  return r.ok() ? kOk : kBadInput;
}

}  // namespace

void AddSecurityCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<SecurityOptions>();
  CLI::App* cmd = app.add_subcommand("security", "DDS-Security files of a deployment");
  cmd->require_subcommand(1);
  CLI::App* init = cmd->add_subcommand(
      "init",
      "Make a CA, an identity and permissions per process and the operator's, and the "
      "governance documents");
  init->add_option("deploy", o->deploy, "deploy file")->required();
  init->add_option("--out", o->dir, "folder to write")->required();
  init->add_option("--days", o->days, "validity of the CA, certificates and permissions")
      ->check(CLI::Range(1, 36500));
  init->add_option("--domains", o->domains,
                   "DDS domain ids the files allow, A-B (default: the deploy file's)");
  init->add_option("--valid-from", o->valid_from, "first day of validity, YYYY-MM-DD (UTC)");
  init->add_option("--ca-key", o->ca_key,
                   "keep the CA's private key in this file, outside --out (default: not kept)");
  init->add_flag("--force", o->force, "replace the files of an existing folder");
  init->callback(
      [o, exit_code] { *exit_code = Guard("security init", [&] { return RunInit(*o); }); });
  CLI::App* check = cmd->add_subcommand(
      "check", "Say which identities are valid, when they expire, and what does not match");
  check->add_option("dir", o->dir, "security folder")->required();
  check->add_option("deploy", o->deploy, "deploy file")->required();
  check->add_option("--protection", o->protection, "encrypt or sign (default: the deploy file's)");
  check->add_option("--domain", o->domain, "domain id (default: the deploy file's)")
      ->check(Within(0, kMaxDomainId));
  check->add_option(
      "--host", o->host,
      "check only what this host needs: its processes' identities and the operator's");
  check->add_flag("--json", o->json, "print a JSON report");
  check->callback(
      [o, exit_code] { *exit_code = Guard("security check", [&] { return RunCheck(*o); }); });
  CLI::App* exp = cmd->add_subcommand(
      "export", "Copy exactly what one host needs from a security folder into a folder of its own");
  exp->add_option("dir", o->dir, "security folder (crest security init's)")->required();
  exp->add_option("deploy", o->deploy, "deploy file")->required();
  exp->add_option("--host", o->host, "the host")->required();
  exp->add_option("--out", o->out, "folder to write")->required();
  exp->add_flag("--force", o->force, "replace the files of an existing folder");
  exp->callback(
      [o, exit_code] { *exit_code = Guard("security export", [&] { return RunExport(*o); }); });
}

}  // namespace crest::cli
