// A DDS Security identity: one directory that helmtune-certs made for one vehicle, station,
// viewer or replay of a fleet (docs/security.md):
//
//   ca.cert.pem       the fleet CA (identity CA and permissions CA)
//   cert.pem key.pem  this identity's certificate and private key
//   governance.p7s    the fleet's governance, signed by the CA
//   permissions.p7s   this identity's permissions, signed by the CA
//   crl.pem           the fleet's revocation list (optional)
//   identity.json     {"name": ..., "role": ..., "fleet": ...}
#pragma once

#include <string>
#include <vector>

namespace helmtune::transport {

enum class SecurityRole { Vehicle, Station, Viewer, Replay };
const char* to_string(SecurityRole role);  // "vehicle", "station", "viewer", "replay"

struct SecurityIdentity {
  std::string directory;
  std::string name;  // the certificate's CN: a vehicle id or a station (sender) name
  SecurityRole role = SecurityRole::Viewer;
  std::string fleet;
  bool has_crl = false;
};

// Reads and checks `directory`. Throws std::runtime_error naming the directory and the file
// that is missing, unreadable or malformed; does not verify signatures (Fast DDS does, when
// the participant is created).
SecurityIdentity load_security_identity(const std::string& directory);

// The file names above, in the order they are checked.
std::vector<std::string> security_files();

// Throws std::runtime_error unless `identity` has `role` (and, when `name` is not empty, that
// name), e.g. "security identity 'desk' in keys/desk is a viewer; helmtune-agent needs a
// vehicle identity named 'charlie'".
void require_role(const SecurityIdentity& identity, SecurityRole role, const std::string& name,
                  const std::string& program);

}  // namespace helmtune::transport
