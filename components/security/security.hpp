#pragma once
// DDS-Security files for a crest deployment: one certificate authority, one identity per process
// and an operator identity, the governance documents and one permissions document per identity,
// all signed by the CA (OMG DDS-Security 1.1, builtin plugins: PKI-DH, Access-Permissions,
// AES-GCM-GMAC). Made and checked with the openssl tool; both Fast DDS 2.9 and Cyclone DDS 0.10
// read them (../DDS-NOTES: subject names "CN=..,O=..,C=.." without spaces, documents signed with
// `openssl smime -sign -text`).
//
// A security folder (crest security init):
//   ca.pem                               the CA (identity CA and permissions CA in one); its key
//                                        is never in the folder (InitOptions::ca_key)
//   governance_encrypt.p7s (.xml)        join access control on, discovery, liveliness and data
//   governance_sign.p7s (.xml)           protected: ENCRYPT, or SIGN (authenticated, readable)
//   identities/<name>/cert.pem, key.pem  one per process of the deploy file, and "operator"
//   identities/<name>/permissions.p7s    what it may publish and subscribe (default DENY)
//   manifest.json                        what was made, from which deploy file, valid when
//
// The vendors' own refusals are generic ("could not create participant"), so every file is
// checked here first (CheckIdentity), naming the file and what is wrong with it.

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace crest::security {

// How the data of every topic travels: encrypted and authenticated, or authenticated only.
enum class Protection { kEncrypt, kSign };
std::optional<Protection> ParseProtection(const std::string& text);  // "encrypt" | "sign"
const char* ToString(Protection p);

// The identity every crest launch (the run's supervisor and recorder, crest launch --update)
// joins a secured deployment with: the only one that may publish controller updates.
inline constexpr const char* kOperator = "operator";

// The files one participant is secured with.
struct IdentityFiles {
  std::filesystem::path identity_ca, certificate, private_key, permissions_ca, governance,
      permissions;
};
IdentityFiles FilesOf(const std::filesystem::path& dir, const std::string& identity,
                      Protection protection);

// What an identity may do: the topics it publishes and subscribes (in the deployment's partition
// and its runs' sub-partitions, on the folder's domains).
struct Grant {
  std::string identity;
  std::vector<std::string> publishes, subscribes;
};

// The highest domain id a governance or permissions document may name (Cyclone DDS 0.10's parser
// refuses more).
inline constexpr int kMaxSecuredDomain = 230;

struct InitOptions {
  int domain_min = 0, domain_max = 0;  // the domains the permissions and governance allow
  std::string partition = "crest";     // grants partition and partition.* (the runs')
  std::chrono::system_clock::time_point valid_from = std::chrono::system_clock::now();
  int days = 365;      // how long the CA, the certificates and the permissions are valid
  std::string deploy;  // the deploy file it was made for (manifest)
  bool force = false;  // replace a folder that already holds a security folder
  // Where the CA's private key is kept, outside the folder: whoever reads it can sign any
  // identity permissions for anything, so it never sits beside the identities every process
  // reads (issue 35). Empty: not kept (a new folder is made to rotate or add an identity).
  std::filesystem::path ca_key;
};

// Makes the folder: CA, one identity and permissions per grant, both governance documents and the
// manifest. Throws InvalidSpec naming what failed (an openssl step and its message, a folder that
// exists and is not empty without force, a name that is not [A-Za-z0-9_-], a validity that has
// already ended, a ca_key inside the folder or already there).
void Init(const std::filesystem::path& dir, const std::vector<Grant>& grants,
          const InitOptions& options);

// Checks one identity's files as a participant will use them: each exists; the certificate chains
// to the CA, has the identity's name and is valid now; the key is the certificate's; the
// governance and permissions are signed by the CA; the permissions grant the certificate's subject
// and are valid now, on `domain`. Throws InvalidSpec "<file>: <reason>" at the first fault.
void CheckIdentity(const IdentityFiles& files, const std::string& identity, int domain);

// A file in the security folder (any depth) that is the CA's private key, whatever its name: with
// it any process that reads the folder re-signs its own permissions (issue 35, finding 11).
// nullopt when there is none. crest security check and crest launch refuse such a folder.
std::optional<std::filesystem::path> FindCaKey(const std::filesystem::path& dir);

// Throws InvalidSpec naming the file when FindCaKey finds one, saying what to do.
void RefuseCaKeyIn(const std::filesystem::path& dir);

// How soon before its end a certificate is reported as expiring.
inline constexpr int kExpiryWarningDays = 30;
// "identity encoder (DIR/identities/encoder/cert.pem) expires within 30 days: ..." for the CA and
// each identity's certificate that ends within kExpiryWarningDays (the permissions end with them).
std::vector<std::string> ExpiryWarnings(const std::filesystem::path& dir,
                                        const std::vector<std::string>& identities,
                                        Protection protection);

// What crest security check reports: per identity, its validity and how its grant compares with
// the one the deployment's wiring needs.
struct IdentityReport {
  std::string identity;
  std::string fault;                 // "" when the files are valid
  std::string not_after;             // the certificate's expiry, as openssl prints it
  std::vector<std::string> missing;  // "publish x" the wiring needs and the permissions lack
  std::vector<std::string> extra;    // "subscribe y" the permissions grant beyond the wiring
};
struct CheckReport {
  std::string ca_not_after;
  std::string ca_key_in_folder;       // the file FindCaKey found, "" when none: not ok
  std::vector<std::string> warnings;  // "identity encoder expires in 12 days (...)"
  std::vector<IdentityReport> identities;
  bool ok() const;
};
CheckReport Check(const std::filesystem::path& dir, const std::vector<Grant>& expected,
                  Protection protection, int domain);

}  // namespace crest::security
