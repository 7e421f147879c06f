#include "security/security.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "common/errors.hpp"

namespace crest::security {

namespace fs = std::filesystem;

std::optional<Protection> ParseProtection(const std::string& text) {
  if (text == "encrypt") return Protection::kEncrypt;
  if (text == "sign") return Protection::kSign;
  return std::nullopt;
}

const char* ToString(Protection p) { return p == Protection::kEncrypt ? "encrypt" : "sign"; }

IdentityFiles FilesOf(const fs::path& dir, const std::string& identity, Protection protection) {
  const fs::path id = dir / "identities" / identity;
  return {dir / "ca.pem",
          id / "cert.pem",
          id / "key.pem",
          dir / "ca.pem",
          dir / (std::string("governance_") + ToString(protection) + ".p7s"),
          id / "permissions.p7s"};
}

namespace {

constexpr const char* kOrganisation = "crest";
constexpr const char* kCountry = "NL";

// The subject of an identity's certificate as the permissions name it (RFC 2253 order, no spaces:
// Cyclone compares it untrimmed, Fast DDS in this order).
std::string Subject(const std::string& name) {
  return "CN=" + name + ",O=" + kOrganisation + ",C=" + kCountry;
}

struct ToolResult {
  int rc = -1;
  std::string out;  // stdout, and stderr interleaved unless err was asked for
  std::string err;  // stderr, when asked for
};

// Runs a program (no shell) and collects what it prints. separate_err: stderr apart from stdout
// (read after stdout ends: openssl's messages are far below a pipe's 64 kB).
ToolResult RunTool(const std::vector<std::string>& args, bool separate_err = false) {
  int out_fds[2], err_fds[2] = {-1, -1};
  if (pipe(out_fds) != 0 || (separate_err && pipe(err_fds) != 0)) return {-1, "pipe failed", ""};
  const pid_t pid = fork();
  if (pid < 0) return {-1, "fork failed", ""};
  if (pid == 0) {
    dup2(out_fds[1], STDOUT_FILENO);
    dup2(separate_err ? err_fds[1] : out_fds[1], STDERR_FILENO);
    for (int fd : {out_fds[0], out_fds[1], err_fds[0], err_fds[1]})
      if (fd >= 0) close(fd);
    const int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  close(out_fds[1]);
  if (separate_err) close(err_fds[1]);
  ToolResult r;
  const auto drain = [](int fd, std::string& into) {
    char buffer[4096];
    ssize_t n;
    while ((n = read(fd, buffer, sizeof buffer)) > 0) into.append(buffer, static_cast<size_t>(n));
    close(fd);
  };
  drain(out_fds[0], r.out);
  if (separate_err) drain(err_fds[0], r.err);
  int status = 0;
  waitpid(pid, &status, 0);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// openssl's telling line: the first that names an error, else the first.
std::string FirstLine(const std::string& text) {
  std::istringstream in(text);
  std::string line, first;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (first.empty()) first = line;
    if (line.find("error") != std::string::npos) return line;
  }
  return first;
}

// Runs openssl; throws InvalidSpec "<what>: openssl <verb>: <its message>" when it fails.
std::string Openssl(std::vector<std::string> args, const std::string& what) {
  args.insert(args.begin(), "openssl");
  const ToolResult r = RunTool(args);
  if (r.rc == 127) throw InvalidSpec("the openssl tool is not installed (apt-get install openssl)");
  if (r.rc != 0) throw InvalidSpec(what + ": openssl " + args[1] + ": " + FirstLine(r.out));
  return r.out;
}

void WriteText(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw InvalidSpec(file.string() + ": cannot be written");
}

std::string Utc(std::chrono::system_clock::time_point t, const char* format) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, format, &tm);
  return buffer;
}
std::string IsoUtc(std::chrono::system_clock::time_point t) { return Utc(t, "%Y-%m-%dT%H:%M:%S"); }

std::string DomainsXml(const InitOptions& o) {
  return "<domains><id_range><min>" + std::to_string(o.domain_min) + "</min><max>" +
         std::to_string(o.domain_max) + "</max></id_range></domains>";
}

std::string GovernanceXml(const InitOptions& o, Protection p) {
  const std::string kind = p == Protection::kEncrypt ? "ENCRYPT" : "SIGN";
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
    << "  <domain_access_rules>\n    <domain_rule>\n      " << DomainsXml(o) << "\n"
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>" << kind << "</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>" << kind << "</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n        <topic_rule>\n"
    << "          <topic_expression>*</topic_expression>\n"
    << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
    << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
    << "          <enable_read_access_control>true</enable_read_access_control>\n"
    << "          <enable_write_access_control>true</enable_write_access_control>\n"
    << "          <metadata_protection_kind>" << kind << "</metadata_protection_kind>\n"
    << "          <data_protection_kind>" << kind << "</data_protection_kind>\n"
    << "        </topic_rule>\n      </topic_access_rules>\n"
    << "    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x.str();
}

std::string PermissionsXml(const Grant& g, const InitOptions& o,
                           std::chrono::system_clock::time_point until) {
  auto rule = [&](const char* element, const std::vector<std::string>& topics) {
    if (topics.empty()) return std::string();
    std::string r = std::string("        <") + element + "><topics>";
    for (const std::string& t : topics) r += "<topic>" + t + "</topic>";
    r += "</topics><partitions><partition>" + o.partition + "</partition><partition>" +
         o.partition + ".*</partition></partitions></" + element + ">\n";
    return r;
  };
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n    <grant name=\"crest_" << g.identity << "\">\n"
    << "      <subject_name>" << Subject(g.identity) << "</subject_name>\n"
    << "      <validity><not_before>" << IsoUtc(o.valid_from) << "</not_before><not_after>"
    << IsoUtc(until) << "</not_after></validity>\n"
    << "      <allow_rule>\n        " << DomainsXml(o) << "\n"
    << rule("publish", g.publishes) << rule("subscribe", g.subscribes) << "      </allow_rule>\n"
    << "      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return x.str();
}

// Signs a document with the CA as S/MIME (clear text, as both vendors read it).
void Sign(const fs::path& dir, const fs::path& ca_key, const fs::path& xml, const fs::path& p7s) {
  Openssl({"smime", "-sign", "-text", "-in", xml.string(), "-out", p7s.string(), "-signer",
           (dir / "ca.pem").string(), "-inkey", ca_key.string()},
          p7s.string());
}

// Whether inner is dir or inside it, by their absolute paths with symbolic links resolved.
bool IsInside(const fs::path& inner, const fs::path& dir) {
  const fs::path a = fs::weakly_canonical(fs::absolute(inner)),
                 d = fs::weakly_canonical(fs::absolute(dir));
  const auto [end, rest] = std::mismatch(d.begin(), d.end(), a.begin(), a.end());
  return end == d.end();
}

// The content of a document signed by the CA, or InvalidSpec naming the file. (On stdout, never
// through a file: a predictable temporary name would be a gift to a local attacker.)
std::string VerifiedContent(const fs::path& p7s, const fs::path& ca) {
  const ToolResult r = RunTool({"openssl", "smime", "-verify", "-text", "-purpose", "any", "-in",
                                p7s.string(), "-CAfile", ca.string()},
                               true);
  if (r.rc == 127) throw InvalidSpec("the openssl tool is not installed (apt-get install openssl)");
  if (r.rc != 0)
    throw InvalidSpec(p7s.string() + ": its signature does not verify against the CA " +
                      ca.string() + " (" + FirstLine(r.err) +
                      "): edited after signing, or signed by another CA");
  return r.out;
}

std::string Between(const std::string& text, const std::string& open, const std::string& close) {
  const size_t a = text.find(open);
  if (a == std::string::npos) return {};
  const size_t b = text.find(close, a + open.size());
  return b == std::string::npos ? std::string() : text.substr(a + open.size(), b - a - open.size());
}

// The topics of the <publish> or <subscribe> rules of a permissions document.
std::set<std::string> Topics(const std::string& xml, const std::string& element) {
  std::set<std::string> topics;
  const std::string open = "<" + element + ">", close = "</" + element + ">";
  for (size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at + 1)) {
    const std::string rule = Between(xml.substr(at), open, close);
    static const std::regex topic("<topic>([^<]*)</topic>");
    for (auto it = std::sregex_iterator(rule.begin(), rule.end(), topic);
         it != std::sregex_iterator(); ++it)
      topics.insert((*it)[1]);
  }
  return topics;
}

// "2027-12-16T22:00:00" -> a time point (UTC); nullopt when malformed.
std::optional<std::chrono::system_clock::time_point> ParseIso(const std::string& text) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return std::nullopt;
  return std::chrono::system_clock::from_time_t(timegm(&tm));
}

void CheckName(const std::string& name) {
  static const std::regex ok("[A-Za-z0-9_-]+");
  if (!std::regex_match(name, ok))
    throw InvalidSpec("identity '" + name +
                      "': a process name in a secured deployment must be letters, digits, _ or -");
}

}  // namespace

void Init(const fs::path& dir, const std::vector<Grant>& grants, const InitOptions& o) {
  if (o.days < 1 || o.days > 36500)
    throw InvalidSpec("--days " + std::to_string(o.days) + " must be in 1..36500");
  if (o.domain_min < 0 || o.domain_max > kMaxSecuredDomain || o.domain_min > o.domain_max)
    throw InvalidSpec("domains " + std::to_string(o.domain_min) + "-" +
                      std::to_string(o.domain_max) + " must be a range within 0.." +
                      std::to_string(kMaxSecuredDomain) +
                      " (Cyclone DDS refuses documents naming a domain beyond 230)");
  for (const Grant& g : grants) CheckName(g.identity);
  const auto until = o.valid_from + std::chrono::hours(24) * o.days;
  if (until <= std::chrono::system_clock::now())
    throw InvalidSpec("--valid-from " + IsoUtc(o.valid_from) + " with --days " +
                      std::to_string(o.days) + " ends " + IsoUtc(until) +
                      " UTC, which is past: the files would be expired as made (nothing made)");
  if (!o.ca_key.empty()) {
    if (IsInside(o.ca_key, dir))
      throw InvalidSpec("--ca-key " + o.ca_key.string() + " is inside " + dir.string() +
                        ": the CA's key must not sit beside the identities every process reads "
                        "(keep it off the hosts)");
    if (fs::exists(o.ca_key) && !o.force)
      throw InvalidSpec("--ca-key " + o.ca_key.string() +
                        " exists: give another path, or --force to replace it");
  }
  std::error_code ec;
  if (fs::exists(dir) && !fs::is_empty(dir, ec) && !o.force)
    throw InvalidSpec(dir.string() +
                      " exists and is not empty: give another --out, or --force to replace its "
                      "security files (every identity made before is then invalid)");
  fs::remove(dir / "ca.key", ec);  // a folder made before the key was kept apart
  fs::create_directories(dir / "identities");
  const std::string start = Utc(o.valid_from, "%Y%m%d%H%M%SZ"), end = Utc(until, "%Y%m%d%H%M%SZ");

  // The CA, self-signed, with the same validity window (openssl ca makes its certificate from a
  // request with explicit dates; -preserveDN keeps the subject's order).
  const fs::path work = dir / ".ca";
  fs::remove_all(work, ec);
  fs::create_directories(work);
  fs::permissions(work, fs::perms::owner_all);
  // The CA's key lives in the work folder while init signs, then moves out or is deleted.
  const fs::path ca_key = work / "ca.key";
  WriteText(work / "index.txt", "");
  WriteText(work / "serial", "1000\n");
  WriteText(work / "ca.cnf",
            "[ ca ]\ndefault_ca = crest\n[ crest ]\ndatabase = " + (work / "index.txt").string() +
                "\nnew_certs_dir = " + work.string() + "\nserial = " + (work / "serial").string() +
                "\ndefault_md = sha256\npolicy = any\nunique_subject = no\n"
                "[ any ]\ncommonName = supplied\norganizationName = optional\n"
                "countryName = optional\n[ ca_ext ]\nbasicConstraints = critical,CA:TRUE\n"
                "keyUsage = critical,keyCertSign,cRLSign,digitalSignature\n"
                "subjectKeyIdentifier = hash\n[ leaf_ext ]\nbasicConstraints = CA:FALSE\n"
                "keyUsage = critical,digitalSignature,keyAgreement\n");
  const auto key_and_request = [&](const fs::path& key, const fs::path& csr,
                                   const std::string& name) {
    Openssl({"req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
             "-keyout", key.string(), "-out", csr.string(), "-subj",
             "/C=" + std::string(kCountry) + "/O=" + kOrganisation + "/CN=" + name},
            key.string());
    fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  };
  const auto issue = [&](const fs::path& csr, const fs::path& cert, bool self, const char* ext) {
    std::vector<std::string> args{"ca",          "-batch",      "-notext",
                                  "-preserveDN", "-config",     (work / "ca.cnf").string(),
                                  "-startdate",  start,         "-enddate",
                                  end,           "-extensions", ext,
                                  "-in",         csr.string(),  "-out",
                                  cert.string(), "-keyfile",    ca_key.string()};
    if (self) {
      args.push_back("-selfsign");
    } else {
      args.insert(args.end(), {"-cert", (dir / "ca.pem").string()});
    }
    Openssl(args, cert.string());
  };
  key_and_request(ca_key, work / "ca.csr", "crest-ca");
  issue(work / "ca.csr", dir / "ca.pem", true, "ca_ext");

  for (const Protection p : {Protection::kEncrypt, Protection::kSign}) {
    const fs::path xml = dir / (std::string("governance_") + ToString(p) + ".xml");
    WriteText(xml, GovernanceXml(o, p));
    Sign(dir, ca_key, xml, FilesOf(dir, "x", p).governance);
  }
  nlohmann::json manifest = {
      {"format", "crest-security"},   {"version", 1},
      {"deploy", o.deploy},           {"domains", {o.domain_min, o.domain_max}},
      {"partition", o.partition},     {"valid_from", IsoUtc(o.valid_from)},
      {"valid_until", IsoUtc(until)}, {"identities", nlohmann::json::object()}};
  for (const Grant& g : grants) {
    const fs::path id = dir / "identities" / g.identity;
    fs::create_directories(id);
    const IdentityFiles f = FilesOf(dir, g.identity, Protection::kEncrypt);
    key_and_request(f.private_key, work / (g.identity + ".csr"), g.identity);
    issue(work / (g.identity + ".csr"), f.certificate, false, "leaf_ext");
    WriteText(id / "permissions.xml", PermissionsXml(g, o, until));
    Sign(dir, ca_key, id / "permissions.xml", f.permissions);
    manifest["identities"][g.identity] = {
        {"subject", Subject(g.identity)}, {"publishes", g.publishes}, {"subscribes", g.subscribes}};
  }
  manifest["ca_key"] = o.ca_key.empty() ? nlohmann::json("not kept")
                                        : nlohmann::json(fs::absolute(o.ca_key).string());
  if (!o.ca_key.empty()) {
    if (!o.ca_key.parent_path().empty()) fs::create_directories(o.ca_key.parent_path());
    // A copy, not a rename: the key's place may be another file system (a removable disk).
    fs::copy_file(ca_key, o.ca_key, fs::copy_options::overwrite_existing);
    fs::permissions(o.ca_key, fs::perms::owner_read | fs::perms::owner_write);
  }
  fs::remove_all(work, ec);
  WriteText(dir / "manifest.json", manifest.dump(2) + "\n");
}

std::optional<fs::path> FindCaKey(const fs::path& dir) {
  const fs::path ca = dir / "ca.pem";
  std::error_code ec;
  if (!fs::is_regular_file(ca, ec)) return std::nullopt;
  const ToolResult ca_public =
      RunTool({"openssl", "x509", "-in", ca.string(), "-noout", "-pubkey"});
  if (ca_public.rc != 0) return std::nullopt;
  std::vector<fs::path> files;
  for (auto it =
           fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it.depth() > 4) it.disable_recursion_pending();
    if (it->is_regular_file(ec) && it->file_size(ec) < 64 * 1024) files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    if (f.filename() == "ca.key") return f;  // by name, whatever it holds
    std::ifstream in(f, std::ios::binary);
    std::string head(4096, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    if (head.find("PRIVATE KEY-----") == std::string::npos) continue;
    const ToolResult key_public = RunTool({"openssl", "pkey", "-in", f.string(), "-pubout"});
    if (key_public.rc == 0 && key_public.out == ca_public.out) return f;
  }
  return std::nullopt;
}

std::vector<std::string> ExpiryWarnings(const fs::path& dir,
                                        const std::vector<std::string>& identities,
                                        Protection protection) {
  std::vector<std::string> out;
  // openssl x509 -checkend N exits 1 when the certificate ends within N seconds.
  const auto expiring = [&](const fs::path& cert, const std::string& what) {
    const ToolResult r = RunTool({"openssl", "x509", "-in", cert.string(), "-noout", "-checkend",
                                  std::to_string(kExpiryWarningDays * 86400)});
    if (r.rc == 1)
      out.push_back(what + " expires within " + std::to_string(kExpiryWarningDays) +
                    " days: make a new folder (crest security init) and distribute it");
  };
  expiring(dir / "ca.pem", "the CA " + (dir / "ca.pem").string());
  for (const std::string& identity : identities) {
    const fs::path cert = FilesOf(dir, identity, protection).certificate;
    expiring(cert, "identity " + identity + " (" + cert.string() + ")");
  }
  return out;
}

void RefuseCaKeyIn(const fs::path& dir) {
  if (const auto key = FindCaKey(dir))
    throw InvalidSpec(key->string() +
                      ": the CA's private key is in the security folder, where every process of "
                      "the deployment can read it and sign itself any permissions: move it off "
                      "the hosts (crest security init --ca-key PATH keeps it outside)");
}

void CheckIdentity(const IdentityFiles& f, const std::string& identity, int domain) {
  for (const fs::path& file :
       {f.identity_ca, f.certificate, f.private_key, f.governance, f.permissions}) {
    if (!fs::is_regular_file(file))
      throw InvalidSpec(file.string() + ": missing (identity " + identity +
                        "; crest security init makes it)");
  }
  // The certificate: issued by this CA and valid now.
  const ToolResult chain =
      RunTool({"openssl", "verify", "-CAfile", f.identity_ca.string(), f.certificate.string()});
  if (chain.rc == 127)
    throw InvalidSpec("the openssl tool is not installed (apt-get install openssl)");
  if (chain.rc != 0) {
    std::string why = FirstLine(chain.out);
    if (chain.out.find("certificate has expired") != std::string::npos)
      why = "it has expired";
    else if (chain.out.find("not yet valid") != std::string::npos)
      why = "it is not valid yet";
    else if (chain.out.find("unable to get local issuer") != std::string::npos ||
             chain.out.find("unable to get issuer") != std::string::npos)
      why = "it was not issued by the CA " + f.identity_ca.string();
    throw InvalidSpec(f.certificate.string() + ": " + why + " (identity " + identity + ")");
  }
  const std::string subject =
      Openssl({"x509", "-in", f.certificate.string(), "-noout", "-subject", "-nameopt", "RFC2253"},
              f.certificate.string());
  const std::string got = Between(subject + "\n", "subject=", "\n");
  if (got != Subject(identity))
    throw InvalidSpec(f.certificate.string() + ": its subject is " + got + ", identity " +
                      identity + " needs " + Subject(identity));
  // The key: the certificate's.
  const std::string from_key =
      Openssl({"pkey", "-in", f.private_key.string(), "-pubout"}, f.private_key.string());
  const std::string from_cert =
      Openssl({"x509", "-in", f.certificate.string(), "-noout", "-pubkey"}, f.certificate.string());
  if (from_key != from_cert)
    throw InvalidSpec(f.private_key.string() + ": not the key of " + f.certificate.string());
  // The documents: signed by the CA; the permissions for this subject, valid now, on this domain.
  VerifiedContent(f.governance, f.permissions_ca);
  const std::string permissions = VerifiedContent(f.permissions, f.permissions_ca);
  const std::string granted = Between(permissions, "<subject_name>", "</subject_name>");
  if (granted != Subject(identity))
    throw InvalidSpec(f.permissions.string() + ": grants " + granted + ", not " +
                      Subject(identity) + " (identity " + identity + ")");
  const auto now = std::chrono::system_clock::now();
  const auto from = ParseIso(Between(permissions, "<not_before>", "</not_before>"));
  const auto until = ParseIso(Between(permissions, "<not_after>", "</not_after>"));
  if (!from || !until) throw InvalidSpec(f.permissions.string() + ": its validity is not readable");
  if (now < *from || now > *until)
    throw InvalidSpec(f.permissions.string() + ": valid from " + IsoUtc(*from) + " to " +
                      IsoUtc(*until) + " UTC, not now (identity " + identity + ")");
  const std::string min = Between(permissions, "<min>", "</min>"),
                    max = Between(permissions, "<max>", "</max>");
  const auto number = [](const std::string& text) {
    return !text.empty() && text.find_first_not_of("0123456789") == std::string::npos &&
                   text.size() < 6
               ? std::stoi(text)
               : -1;
  };
  if (number(min) < 0 || number(max) < 0 || domain < number(min) || domain > number(max))
    throw InvalidSpec(f.permissions.string() + ": grants domains " + min + "-" + max +
                      ", not domain " + std::to_string(domain) +
                      " (crest security init --domains makes others)");
}

bool CheckReport::ok() const {
  return ca_key_in_folder.empty() &&
         std::all_of(identities.begin(), identities.end(),
                     [](const IdentityReport& r) { return r.fault.empty() && r.missing.empty(); });
}

CheckReport Check(const fs::path& dir, const std::vector<Grant>& expected, Protection protection,
                  int domain) {
  CheckReport report;
  const fs::path ca = dir / "ca.pem";
  if (!fs::is_regular_file(ca))
    throw InvalidSpec(ca.string() + ": missing (not a security folder)");
  report.ca_not_after =
      Between(Openssl({"x509", "-in", ca.string(), "-noout", "-enddate"}, ca.string()) + "\n",
              "notAfter=", "\n");
  if (const auto key = FindCaKey(dir)) report.ca_key_in_folder = key->string();
  std::vector<std::string> identities;
  for (const Grant& g : expected) identities.push_back(g.identity);
  report.warnings = ExpiryWarnings(dir, identities, protection);
  for (const Grant& g : expected) {
    IdentityReport r;
    r.identity = g.identity;
    const IdentityFiles f = FilesOf(dir, g.identity, protection);
    try {
      CheckIdentity(f, g.identity, domain);
      r.not_after =
          Between(Openssl({"x509", "-in", f.certificate.string(), "-noout", "-enddate"}, "") + "\n",
                  "notAfter=", "\n");
      const std::string xml = VerifiedContent(f.permissions, f.permissions_ca);
      for (const auto& [element, wanted] : {std::pair{std::string("publish"), &g.publishes},
                                            std::pair{std::string("subscribe"), &g.subscribes}}) {
        const std::set<std::string> have = Topics(xml, element);
        const std::set<std::string> want(wanted->begin(), wanted->end());
        for (const std::string& t : want)
          if (!have.count(t)) r.missing.push_back(element + " " + t);
        for (const std::string& t : have)
          if (!want.count(t)) r.extra.push_back(element + " " + t);
      }
    } catch (const InvalidSpec& e) {
      r.fault = e.what();
    }
    report.identities.push_back(std::move(r));
  }
  return report;
}

}  // namespace crest::security
