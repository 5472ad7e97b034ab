#include "api/service/tls.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "api/service/auth.h"

namespace coevo::api {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Certificate = std::unique_ptr<X509, X509Free>;

std::unique_ptr<BIO, BioFree> Memory(const std::string& pem) {
  return std::unique_ptr<BIO, BioFree>(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// Every PEM certificate in `pem`, in order.
std::vector<Certificate> Certificates(const std::string& pem) {
  std::vector<Certificate> out;
  auto bio = Memory(pem);
  while (bio) {
    X509* x = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr);
    if (x == nullptr) break;
    out.emplace_back(x);
  }
  ERR_clear_error();  // the end of the input reads as an error
  return out;
}

absl::Status Refused(const std::string& flag, const std::string& path, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat(flag, " ", path, ": ", why));
}

}  // namespace

absl::StatusOr<ServerTls> ReadServerTls(const TlsOptions& o) {
  if (o.cert_file.empty() != o.key_file.empty()) {
    return absl::InvalidArgumentError(o.cert_file.empty() ? "--tls-cert: needed with --tls-key"
                                                          : "--tls-key: needed with --tls-cert");
  }
  if (o.cert_file.empty()) {
    return absl::InvalidArgumentError(o.client_ca_file.empty()
                                          ? "--tls-cert: no TLS files given"
                                          : "--tls-client-ca: needs --tls-cert and --tls-key (the server's own certificate)");
  }
  ServerTls tls;
  auto cert = ReadFlagFile("--tls-cert", o.cert_file, /*secret=*/false);
  if (!cert.ok()) return cert.status();
  auto key = ReadFlagFile("--tls-key", o.key_file, /*secret=*/true);
  if (!key.ok()) return key.status();
  tls.cert_chain = *std::move(cert);
  tls.private_key = *std::move(key);

  const auto chain = Certificates(tls.cert_chain);
  if (chain.empty()) return Refused("--tls-cert", o.cert_file, "holds no PEM certificate (-----BEGIN CERTIFICATE-----)");
  if (X509_cmp_current_time(X509_get0_notAfter(chain.front().get())) < 0) {
    return Refused("--tls-cert", o.cert_file, "the certificate has expired");
  }
  std::unique_ptr<EVP_PKEY, KeyFree> private_key;
  {
    auto bio = Memory(tls.private_key);
    // No passphrase callback: an encrypted key is refused rather than asked for on a terminal.
    private_key.reset(PEM_read_bio_PrivateKey(bio.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr));
    ERR_clear_error();
  }
  if (!private_key) {
    return Refused("--tls-key", o.key_file, "holds no unencrypted PEM private key (-----BEGIN PRIVATE KEY-----)");
  }
  if (X509_check_private_key(chain.front().get(), private_key.get()) != 1) {
    ERR_clear_error();
    return Refused("--tls-key", o.key_file, absl::StrCat("does not match the certificate of --tls-cert ", o.cert_file));
  }
  if (!o.client_ca_file.empty()) {
    auto ca = ReadFlagFile("--tls-client-ca", o.client_ca_file, /*secret=*/false);
    if (!ca.ok()) return ca.status();
    if (Certificates(*ca).empty()) {
      return Refused("--tls-client-ca", o.client_ca_file, "holds no PEM certificate (-----BEGIN CERTIFICATE-----)");
    }
    tls.client_ca = *std::move(ca);
  }
  return tls;
}

}  // namespace coevo::api
