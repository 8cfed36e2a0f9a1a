// The DDS Security 1.1 documents of a fleet: the governance (one for the fleet) and one
// permissions file per identity, as Fast DDS 2.9 reads them (elements in the order of the
// OMG XSDs omg_shared_ca_governance.xsd and omg_shared_ca_permissions.xsd).
#pragma once

#include <chrono>
#include <string>

#include "helmtune/certs/fleet.hpp"

namespace helmtune::certs {

// Domains the governance and every grant cover (Fast DDS maps ids up to 232 to ports).
inline constexpr int kMinDomainId = 0;
inline constexpr int kMaxDomainId = 232;

// A grant's validity: the identity certificate's notBefore and notAfter (UTC).
struct Validity {
  std::chrono::sys_seconds not_before{};
  std::chrono::sys_seconds not_after{};
};

// "2026-12-20T07:30:00": the XSD dateTime form Fast DDS parses (no zone; UTC here).
std::string xml_time(std::chrono::sys_seconds t);

std::string governance_xml(const Fleet& fleet);

// `subject_name` is the certificate's subject as RFC 2253 prints it
// (openssl x509 -subject -nameopt RFC2253).
std::string permissions_xml(const Fleet& fleet, const Identity& identity,
                            const std::string& subject_name, const Validity& validity);

// The subject the keystore gives an identity's certificate, in RFC 2253 order.
std::string identity_subject(const Fleet& fleet, const Identity& identity);

}  // namespace helmtune::certs
