// The flags several commands share, each defined once: where and how pairs are evaluated
// (--threads, --evaluator, --steps) and how a client reaches a server (--tls, --token-file, ...).
#include <optional>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cpp/client.h"
#include "io/message_file.h"

namespace coevo::cli {

void AddThreadsFlag(CLI::App* cmd, int* threads, const std::string& whose) {
  // Refused where it is parsed, in the words `coevo serve` uses, whichever command takes it.
  const CLI::Validator not_negative(
      [](std::string& value) -> std::string {
        long long n = 0;
        return absl::SimpleAtoi(value, &n) && n < 0 ? value + " must be >= 0 (0 = all cores)" : std::string();
      },
      "");
  cmd->add_option("--threads", *threads, absl::StrCat(whose, " threads; 0 = all cores"))
      ->check(not_negative)
      ->capture_default_str();
}

void AddEvaluatorFlag(CLI::App* cmd, std::string* evaluator) {
  cmd->add_option("--evaluator", *evaluator, EvaluatorFlagHelp())->capture_default_str();
}

void AddStepsFlag(CLI::App* cmd, std::optional<unsigned>* steps, const std::string& help) {
  cmd->add_option("--steps", *steps, help);
}

void AddConnectionFlags(CLI::App* cmd, client::ConnectionFiles* files, bool client_cert_flags) {
  if (client_cert_flags) {
    files->cert_flag = "--client-cert";
    files->key_flag = "--client-key";
  }
  cmd->add_flag("--tls", files->tls, "Connect over TLS, trusting the system's certificate authorities");
  cmd->add_option("--tls-ca", files->tls_ca, "Connect over TLS, trusting this CA certificate (PEM)");
  cmd->add_option(files->cert_flag, files->tls_cert, "This client's certificate (PEM), for a server that asks for one");
  cmd->add_option(files->key_flag, files->tls_key, "Its private key (PEM)");
  cmd->add_option("--token-file", files->token_file, "A file holding this client's token, sent with every call")
      ->envname("COEVO_TOKEN_FILE");
}

absl::Status ReadMessageFlag(const std::string& flag, const std::string& path, google::protobuf::Message* message) {
  if (absl::Status s = io::ReadMessageFile(path, message); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(flag, ": ", s.message()));
  }
  return absl::OkStatus();
}

}  // namespace coevo::cli
