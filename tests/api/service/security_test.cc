// Identity and transport (docs/SERVICE.md, "Security"): TLS and mutual TLS with certificates made
// by openssl for each test run, plaintext on loopback only, bearer tokens on every call, and
// experiments that only their owner may change while every token may read them.
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "api/service/server.h"
#include "api/store/experiment_id.h"
#include "cpp/client.h"
#include "service_test_support.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;

constexpr char kAliceToken[] = "alice-0123456789abcdef0123456789";
constexpr char kBobToken[] = "bob-0123456789abcdef0123456789ab";

// A throwaway PKI: a CA, a server certificate it signed for localhost and 127.0.0.1 (and an
// expired one), a client certificate it signed, and another CA that signed nothing of these.
struct Pki {
  std::string dir;
  std::string File(const std::string& name) const { return dir + "/" + name; }
  std::string Read(const std::string& name) const {
    std::ifstream in(File(name));
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
};

const Pki& TestPki() {
  static const Pki* pki = [] {
    auto* p = new Pki{TempDir()};
    const std::string script = p->File("make-pki.sh");
    std::ofstream(script)
        << "set -e\n"
        << "key() { openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout $1.key -out $1.csr "
           "-subj \"/CN=$2\"; }\n"
        << "ca() { openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout $1.key -out "
           "$1.crt -days 2 -subj \"/CN=$2\"; }\n"
        << "sign() { openssl x509 -req -in $1.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days $3 $4 -out $2.crt; }\n"
        << "ca ca 'coevo test CA'; ca other 'another CA'\n"
        << "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' >san.ext\n"
        << "key server localhost; sign server server 2 '-extfile san.ext'; sign server expired -1 '-extfile san.ext'\n"
        << "key client alice; sign client client 2 ''\n"
        << "chmod 600 *.key *.csr\n";
    const int rc = std::system(absl::StrCat("cd '", p->dir, "' && bash make-pki.sh >pki.log 2>&1").c_str());
    if (rc != 0) ADD_FAILURE() << "openssl could not make the test certificates (exit " << rc << ")";
    return p;
  }();
  return *pki;
}

std::string TokensFile() {
  const std::string path = TestPki().File("tokens");
  std::ofstream(path) << "# who may call\nalice " << kAliceToken << "\nbob " << kBobToken << "\n";
  chmod(path.c_str(), 0600);
  return path;
}

ServeOptions Options(const std::string& listen = "127.0.0.1:0") {
  ServeOptions o;
  o.listen = listen;
  o.db = TempDir() + "/coevo.db";
  return o;
}

ServeOptions TlsServe(const std::string& listen = "127.0.0.1:0") {
  ServeOptions o = Options(listen);
  o.tls.cert_file = TestPki().File("server.crt");
  o.tls.key_file = TestPki().File("server.key");
  return o;
}

std::unique_ptr<Server> Start(const ServeOptions& options) {
  auto s = Server::Start(options);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

std::string Target(const Server& s) { return absl::StrCat("127.0.0.1:", s.port()); }

client::Connection TrustingTestCa() {
  client::Connection c;
  c.tls = true;
  c.root_certificates = TestPki().Read("ca.crt");
  return c;
}

client::Connection WithToken(const char* token, client::Connection c = {}) {
  c.token = token;
  return c;
}

// --- Transport ---------------------------------------------------------------------------------

// A plaintext server on `listen` does not start: INVALID_ARGUMENT, its message the flag and
// value followed by `reason`, and the store never opened. Returns the message.
std::string ExpectRefusedBeforeTheStoreIsOpened(const std::string& listen, const std::string& reason) {
  SCOPED_TRACE(listen);
  ServeOptions o = Options(listen);
  auto s = Server::Start(o);
  EXPECT_FALSE(s.ok());
  if (s.ok()) return "";
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr(absl::StrCat("--listen ", listen, ": ", reason)));
  EXPECT_FALSE(std::ifstream(o.db).good()) << "the store was opened";
  return std::string(s.status().message());
}

TEST(Security, PlaintextOnANetworkAddressIsRefusedBeforeTheStoreIsOpened) {
  for (const char* listen : {"0.0.0.0:0", "[::]:0", ":0"}) {
    EXPECT_THAT(ExpectRefusedBeforeTheStoreIsOpened(listen, "plaintext is served on a loopback address only"),
                HasSubstr("--tls-cert and --tls-key"));
  }
  // The same address with TLS is served.
  EXPECT_NE(Start(TlsServe("0.0.0.0:0")), nullptr);
}

TEST(Security, AListenAddressThatIsNotHostAndPortIsRefusedAsSuch) {
  for (const char* listen : {"garbage", "127.0.0.1", "127.0.0.1:http", "127.0.0.1:70000", "localhost:-1"}) {
    ExpectRefusedBeforeTheStoreIsOpened(listen, "not HOST:PORT with a port in 0..65535");
  }
}

TEST(Security, ATlsServerAnswersAClientThatTrustsItsCa) {
  auto server = Start(TlsServe());
  ASSERT_NE(server, nullptr);
  for (const std::string& target : {Target(*server), absl::StrCat("localhost:", server->port())}) {
    SCOPED_TRACE(target);
    client::Client c(target, TrustingTestCa());
    auto e = c.CreateExperiment(SmallSpec());
    ASSERT_TRUE(e.ok()) << e.status();
    EXPECT_TRUE(c.GetExperiment(e->id()).ok());
  }
}

TEST(Security, AClientThatDoesNotTrustTheServersCaIsRefusedWithAClearError) {
  auto server = Start(TlsServe());
  ASSERT_NE(server, nullptr);
  client::Connection system_roots;
  system_roots.tls = true;
  client::Connection other_ca = system_roots;
  other_ca.root_certificates = TestPki().Read("other.crt");
  for (const auto& connection : {system_roots, other_ca}) {
    client::Client c(Target(*server), connection, 5);
    auto listed = c.ListExperiments();
    ASSERT_FALSE(listed.ok());
    EXPECT_EQ(listed.status().code(), absl::StatusCode::kUnavailable);
    EXPECT_THAT(std::string(listed.status().message()), HasSubstr("certificate verify failed"));
    EXPECT_THAT(std::string(listed.status().message()), HasSubstr("give the CA that signed it, --tls-ca"));
  }
  client::Client plaintext(Target(*server), 5);
  auto listed = plaintext.ListExperiments();
  EXPECT_EQ(listed.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(listed.status().message()), HasSubstr("if the server serves TLS, connect with --tls-ca"));
}

TEST(Security, BadTlsFilesAreRefusedNamingTheFlagAndTheFile) {
  const Pki& pki = TestPki();
  const std::string loose_key = pki.File("loose.key");
  std::ofstream(loose_key) << pki.Read("server.key");
  chmod(loose_key.c_str(), 0644);
  struct Case {
    const char* what;
    std::string cert, key, client_ca, expected;
  };
  const std::vector<Case> cases = {
      {"a key that is not the certificate's", pki.File("server.crt"), pki.File("client.key"), "",
       absl::StrCat("--tls-key ", pki.File("client.key"), ": does not match the certificate of --tls-cert ",
                    pki.File("server.crt"))},
      {"a certificate file that is missing", pki.File("none.crt"), pki.File("server.key"), "",
       absl::StrCat("--tls-cert ", pki.File("none.crt"), ": cannot read: No such file or directory")},
      {"a certificate file without a certificate", pki.File("server.key"), pki.File("server.key"), "",
       absl::StrCat("--tls-cert ", pki.File("server.key"), ": holds no PEM certificate")},
      {"a key file without a key", pki.File("server.crt"), pki.File("server.csr"), "",
       absl::StrCat("--tls-key ", pki.File("server.csr"), ": holds no unencrypted PEM private key")},
      {"a certificate that has expired", pki.File("expired.crt"), pki.File("server.key"), "",
       absl::StrCat("--tls-cert ", pki.File("expired.crt"), ": the certificate has expired")},
      {"a key that others may read", pki.File("server.crt"), loose_key, "",
       absl::StrCat("--tls-key ", loose_key, ": others may read or write it (mode 0644)")},
      {"a certificate without its key", pki.File("server.crt"), "", "", "--tls-key: needed with --tls-cert"},
      {"a key without its certificate", "", pki.File("server.key"), "", "--tls-cert: needed with --tls-key"},
      {"a client CA without a server certificate", "", "", pki.File("ca.crt"),
       "--tls-client-ca: needs --tls-cert and --tls-key"},
      {"a client CA file without a certificate", pki.File("server.crt"), pki.File("server.key"), pki.File("ca.key"),
       absl::StrCat("--tls-client-ca ", pki.File("ca.key"), ": holds no PEM certificate")},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    ServeOptions o = Options();
    o.tls = {c.cert, c.key, c.client_ca};
    auto s = Server::Start(o);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(s.status().message()), HasSubstr(c.expected));
    EXPECT_FALSE(std::ifstream(o.db).good()) << "the store was opened";
  }
}

TEST(Security, WithAClientCaOnlyClientsShowingACertificateItSignedAreServed) {
  ServeOptions o = TlsServe();
  o.tls.client_ca_file = TestPki().File("ca.crt");
  auto server = Start(o);
  ASSERT_NE(server, nullptr);
  client::Client anonymous(Target(*server), TrustingTestCa(), 5);
  const absl::Status refused = anonymous.ListExperiments().status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(refused.message()), HasSubstr("connect with --tls-cert and --tls-key")) << refused;
  client::Connection with_certificate = TrustingTestCa();
  with_certificate.certificate_chain = TestPki().Read("client.crt");
  with_certificate.private_key = TestPki().Read("client.key");
  client::Client c(Target(*server), with_certificate);
  auto e = c.CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok()) << e.status();
  // A certificate of another CA is not enough.
  client::Connection foreign = TrustingTestCa();
  foreign.certificate_chain = TestPki().Read("other.crt");
  foreign.private_key = TestPki().Read("other.key");
  client::Client stranger(Target(*server), foreign, 5);
  const absl::Status foreign_refused = stranger.GetExperiment(e->id()).status();
  EXPECT_EQ(foreign_refused.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(foreign_refused.message()), HasSubstr("was not signed by its CA")) << foreign_refused;
}

// --- Tokens ------------------------------------------------------------------------------------

TEST(Security, WithTokensEveryCallWithoutAValidTokenIsUnauthenticated) {
  ServeOptions o = TlsServe();
  o.tokens_file = TokensFile();
  auto server = Start(o);
  ASSERT_NE(server, nullptr);
  client::Client alice(Target(*server), WithToken(kAliceToken, TrustingTestCa()));
  auto e = alice.CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok()) << e.status();
  const std::string id = e->id();
  for (const char* token : {"", "nobody-0123456789abcdef01234567"}) {
    SCOPED_TRACE(token);
    client::Client c(Target(*server), WithToken(token, TrustingTestCa()));
    auto expect_refused = [&](const absl::Status& s, const char* call) {
      EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated) << call << ": " << s;
      EXPECT_THAT(std::string(s.message()), HasSubstr("authorization: ")) << call;
      if (token[0] != '\0') {
        EXPECT_THAT(std::string(s.message()), ::testing::Not(HasSubstr(token))) << call;
      }
    };
    v1::EvaluateRequest evaluate;
    evaluate.set_experiment_id(id);
    v1::PairFitness result;
    result.set_id(1);
    result.set_distance_cm(1);
    expect_refused(c.CreateExperiment(SmallSpec()).status(), "CreateExperiment");
    expect_refused(c.GetExperiment(id).status(), "GetExperiment");
    expect_refused(c.ListExperiments().status(), "ListExperiments");
    expect_refused(c.Ask(id, v1::POPULATION_CONTROLLERS, 1).status(), "Ask");
    expect_refused(c.AskPairs(id, 1).status(), "AskPairs");
    expect_refused(c.Tell(id, {result}).status(), "Tell");
    expect_refused(c.Evaluate(evaluate).status(), "Evaluate");
    expect_refused(c.GetBest(id).status(), "GetBest");
    expect_refused(c.Watch(id, [](const v1::Progress&) { return false; }), "Watch");
    expect_refused(c.Run(id, [](const v1::Progress&) { return false; }), "Run");
    expect_refused(c.CancelExperiment(id).status(), "CancelExperiment");
    expect_refused(c.DeleteExperiment(id), "DeleteExperiment");
  }
  // Nothing of it happened.
  auto after = alice.GetExperiment(id);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->state(), v1::CREATED);
  auto listed = alice.ListExperiments();
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->size(), 1u);
}

TEST(Security, TheHealthServiceAnswersWithoutAToken) {
  ServeOptions o = Options();
  o.tokens_file = TokensFile();
  auto server = Start(o);
  ASSERT_NE(server, nullptr);
  std::string response;
  const grpc::Status status = CheckHealth(Target(*server), &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response, std::string("\x08\x01", 2));  // status: SERVING
}

TEST(Security, OnlyTheOwnerMayChangeAnExperimentWhileEveryTokenMayReadIt) {
  ServeOptions o = Options();  // plaintext on loopback: the token is sent all the same
  o.tokens_file = TokensFile();
  auto server = Start(o);
  ASSERT_NE(server, nullptr);
  client::Client alice(Target(*server), WithToken(kAliceToken));
  client::Client bob(Target(*server), WithToken(kBobToken));
  auto e = alice.CreateExperiment(SmallSpec());
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->owner(), "alice");
  const std::string id = e->id();
  auto asked = alice.AskPairs(id, 2, "alice's worker");
  ASSERT_TRUE(asked.ok()) << asked.status();
  ASSERT_EQ(asked->size(), 2u);
  const std::vector<v1::PairFitness> results = FakeResults(*asked);

  // Bob may not change it...
  auto expect_denied = [&](const absl::Status& s, const std::string& what) {
    EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied) << what << ": " << s;
    EXPECT_THAT(std::string(s.message()),
                HasSubstr(absl::StrCat("experiment_id: experiment ", id, " is owned by alice: only its owner may ", what)));
  };
  expect_denied(bob.Tell(id, results).status(), "tell it");
  expect_denied(bob.Ask(id, v1::POPULATION_CONTROLLERS, 1).status(), "ask for its pairs");
  expect_denied(bob.AskPairs(id, 1).status(), "ask for its pairs");
  expect_denied(bob.Run(id, [](const v1::Progress&) { return false; }), "run it");
  expect_denied(bob.CancelExperiment(id).status(), "cancel it");
  expect_denied(bob.DeleteExperiment(id), "delete it");
  // ...but may read it: Get, List, Watch, GetBest, and Evaluate on its robot and physics.
  auto seen = bob.GetExperiment(id);
  ASSERT_TRUE(seen.ok()) << seen.status();
  EXPECT_EQ(seen->owner(), "alice");
  EXPECT_EQ(seen->evaluations(), 0u);  // nothing bob told was kept
  auto listed = bob.ListExperiments();
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ(listed->front().owner(), "alice");
  int watched = 0;
  EXPECT_TRUE(bob.Watch(id, [&](const v1::Progress&) { return ++watched < 1; }).ok());
  EXPECT_EQ(watched, 1);
  EXPECT_TRUE(bob.GetBest(id).ok());
  v1::EvaluateRequest evaluate;
  evaluate.set_experiment_id(id);
  *evaluate.add_pairs() = asked->front().pair();
  auto evaluated = bob.Evaluate(evaluate);
  ASSERT_TRUE(evaluated.ok()) << evaluated.status();
  EXPECT_EQ(evaluated->size(), 1u);
  // Bob's own experiment is his; an unknown one is NOT_FOUND, not PERMISSION_DENIED.
  auto his = bob.CreateExperiment(SmallSpec());
  ASSERT_TRUE(his.ok());
  EXPECT_EQ(his->owner(), "bob");
  EXPECT_TRUE(bob.AskPairs(his->id(), 1).ok());
  EXPECT_EQ(bob.CancelExperiment(*NewExperimentId()).status().code(), absl::StatusCode::kNotFound);

  // Alice may do everything.
  auto told = alice.Tell(id, results);
  ASSERT_TRUE(told.ok()) << told.status();
  EXPECT_EQ(told->accepted(), 2u);
  auto cancelled = alice.CancelExperiment(id);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  EXPECT_EQ(cancelled->state(), v1::CANCELLED);
  EXPECT_TRUE(alice.DeleteExperiment(id).ok());
  EXPECT_EQ(bob.GetExperiment(id).status().code(), absl::StatusCode::kNotFound);
}

TEST(Security, OnlyTheOwnerMayProposeAnExternalPopulationsGenomesWhileOthersReadTheirResults) {
  ServeOptions o = Options();
  o.tokens_file = TokensFile();
  auto server = Start(o);
  ASSERT_NE(server, nullptr);
  client::Client alice(Target(*server), WithToken(kAliceToken));
  client::Client bob(Target(*server), WithToken(kBobToken));
  v1::ExperimentSpec spec = SmallSpec(2, 4);
  spec.set_controller_optimizer(v1::CONTROLLER_OPTIMIZER_EXTERNAL);
  spec.mutable_external_controllers()->set_population_size(4);
  auto e = alice.CreateExperiment(spec);
  ASSERT_TRUE(e.ok()) << e.status();
  ASSERT_EQ(e->awaiting_proposals_size(), 1);
  std::vector<v1::Genome> genomes(4);
  for (int i = 0; i < 4; ++i) {
    for (std::uint32_t w = 0; w < e->awaiting_proposals(0).genome_length(); ++w) {
      genomes[i].mutable_controller()->add_weights(0.01 * (i + 1) * (w % 5));
    }
  }
  auto denied = bob.Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, genomes);
  EXPECT_EQ(denied.status().code(), absl::StatusCode::kPermissionDenied) << denied.status();
  EXPECT_THAT(std::string(denied.status().message()), HasSubstr("is owned by alice: only its owner may propose its genomes"));
  auto results = bob.GetProposalResults(e->id(), v1::POPULATION_CONTROLLERS, 0);
  ASSERT_TRUE(results.ok()) << results.status();
  EXPECT_FALSE(results->complete());
  auto proposed = alice.Propose(e->id(), v1::POPULATION_CONTROLLERS, 0, genomes);
  ASSERT_TRUE(proposed.ok()) << proposed.status();
  auto after = bob.GetExperiment(e->id());
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->awaiting_proposals_size(), 0) << "alice's genomes, not bob's, filled the generation";
}

TEST(Security, OwnersSurviveARestartAndExperimentsFromBeforeTokensAreAnyones) {
  ServeOptions o = Options();
  std::string owned_id, unowned_id;
  {
    auto open = Start(o);  // no tokens: nobody is asked who they are
    ASSERT_NE(open, nullptr);
    client::Client anyone(Target(*open));
    auto unowned = anyone.CreateExperiment(SmallSpec());
    ASSERT_TRUE(unowned.ok());
    EXPECT_EQ(unowned->owner(), "");
    unowned_id = unowned->id();
    // Without tokens, a token sent is not looked at and anyone may change anything.
    client::Client other(Target(*open), WithToken("whatever-0123456789abcdef"));
    EXPECT_TRUE(other.AskPairs(unowned_id, 1).ok());
  }
  o.tokens_file = TokensFile();
  {
    auto server = Start(o);
    ASSERT_NE(server, nullptr);
    client::Client alice(Target(*server), WithToken(kAliceToken));
    auto owned = alice.CreateExperiment(SmallSpec());
    ASSERT_TRUE(owned.ok());
    owned_id = owned->id();
  }
  auto restarted = Start(o);
  ASSERT_NE(restarted, nullptr);
  client::Client bob(Target(*restarted), WithToken(kBobToken));
  auto owned = bob.GetExperiment(owned_id);
  ASSERT_TRUE(owned.ok());
  EXPECT_EQ(owned->owner(), "alice");
  EXPECT_EQ(bob.CancelExperiment(owned_id).status().code(), absl::StatusCode::kPermissionDenied);
  auto cancelled = bob.CancelExperiment(unowned_id);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  EXPECT_EQ(cancelled->owner(), "");
}

// --- Ids ---------------------------------------------------------------------------------------

TEST(Security, ExperimentIdsAreRandomNeverRepeatAndListedInCreationOrder) {
  auto server = Start(Options());
  ASSERT_NE(server, nullptr);
  client::Client c(Target(*server));
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (int i = 0; i < 6; ++i) {
    auto e = c.CreateExperiment(SmallSpec());
    ASSERT_TRUE(e.ok()) << e.status();
    EXPECT_TRUE(IsRandomExperimentId(e->id())) << e->id();
    EXPECT_TRUE(seen.insert(e->id()).second) << e->id() << " given twice";
    ids.push_back(e->id());
    if (i % 2 == 1) {  // one in two deleted at once: its id does not come back
      ASSERT_TRUE(c.DeleteExperiment(e->id()).ok());
      ids.pop_back();
    }
  }
  auto listed = c.ListExperiments();
  ASSERT_TRUE(listed.ok());
  std::vector<std::string> order;
  for (const auto& e : *listed) order.push_back(e.id());
  EXPECT_EQ(order, ids) << "oldest first, whatever the ids";
  // Pages follow creation too, one experiment a page.
  v1::ListExperimentsRequest page;
  page.set_page_size(1);
  std::vector<std::string> paged;
  do {
    auto reply = c.ListExperimentsPage(page);
    ASSERT_TRUE(reply.ok()) << reply.status();
    for (const auto& e : reply->experiments()) paged.push_back(e.id());
    page.set_page_token(reply->next_page_token());
  } while (!page.page_token().empty() && paged.size() < 10);
  EXPECT_EQ(paged, ids);
}

}  // namespace
}  // namespace coevo::api
