// The TLS files of `coevo serve` (docs/SERVICE.md, "Security"), read and checked before the
// server starts so that a bad one is refused naming its flag: gRPC itself only fails to listen,
// saying nothing of which file or why.
#pragma once

#include <string>

#include "absl/status/statusor.h"

namespace coevo::api {

struct TlsOptions {
  std::string cert_file;       // --tls-cert: the server's certificate chain (PEM), leaf first
  std::string key_file;        // --tls-key: its private key (PEM, unencrypted)
  std::string client_ca_file;  // --tls-client-ca: if set, clients must show a certificate it signed (mTLS)
  bool enabled() const { return !cert_file.empty() || !key_file.empty() || !client_ca_file.empty(); }
};

// What gRPC's SslServerCredentials take, every file checked.
struct ServerTls {
  std::string cert_chain;
  std::string private_key;
  std::string client_ca;  // empty: no client certificates asked for
};

// INVALID_ARGUMENT naming the flag and the file: one of --tls-cert and --tls-key without the
// other, --tls-client-ca without them, a file that cannot be read, holds no PEM certificate (or
// key), a certificate that has expired, a key that does not match the certificate, a key file
// that others may read.
absl::StatusOr<ServerTls> ReadServerTls(const TlsOptions& options);

}  // namespace coevo::api
