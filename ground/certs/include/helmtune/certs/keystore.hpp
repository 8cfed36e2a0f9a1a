// The fleet keystore on disk (docs/security.md describes the layout): the fleet CA, its
// revocation database and one directory per identity with what that participant loads.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "helmtune/certs/documents.hpp"
#include "helmtune/certs/fleet.hpp"
#include "helmtune/certs/openssl.hpp"

namespace helmtune::certs {

inline constexpr int kCaValidDays = 3650;

struct CreateReport {
  bool ca_created = false;
  std::vector<std::string> added;               // identities issued now
  std::vector<std::string> kept;                // identities whose key and cert were kept
  std::vector<std::string> not_in_description;  // in DIR/identities, left untouched
};

// Makes or updates the keystore in `dir` from `fleet`: an existing CA and existing identities
// are kept, new identities are issued, the governance and every permissions file of the
// description are signed again and the CRL is renewed. Files are created with umask 077.
CreateReport create_keystore(const Fleet& fleet, const std::filesystem::path& dir,
                             const Openssl& openssl);

struct RevokeReport {
  std::string serial;                           // hex, as openssl prints it
  std::vector<std::filesystem::path> redeploy;  // identity dirs that need the new crl.pem
};

// Revokes `name`'s certificate, writes the new CRL into ca/ and every identity dir and
// removes `name` from dir/fleet.json.
RevokeReport revoke_identity(const std::filesystem::path& dir, const std::string& name,
                             const Openssl& openssl);

struct IdentityStatus {
  std::string name;
  std::string role;
  std::string serial;     // hex
  std::string not_after;  // "2027-12-20 07:30:00Z"
  bool revoked = false;
};

// Every identity dir of the keystore, by name.
std::vector<IdentityStatus> list_identities(const std::filesystem::path& dir,
                                            const Openssl& openssl);

}  // namespace helmtune::certs
