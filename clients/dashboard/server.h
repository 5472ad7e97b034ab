// `coevo dashboard`'s web server: the pages (experiments, one experiment, compare, a study), the
// JSON API they read (docs/VIEWING.md) and a stream of server-sent events per experiment page,
// over cpp-httplib. It only reads unless started with allow_control, and then cancels and deletes
// through the service, with the dashboard's own token, so that the service's ownership rules
// apply.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "dashboard/runs_source.h"
#include "dashboard/source.h"

namespace httplib {
class Server;
}

namespace coevo::dashboard {

// The 3D replay page of a best pair (re-simulated): given by the program, which holds the physics.
using ReplayPage = std::function<absl::StatusOr<std::string>(const BestPairToReplay& best)>;

struct DashboardOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (port() says which)
  // HTTPS with these files (PEM; the caller checks them); both empty: plain HTTP, which the
  // caller allows on a loopback address only.
  std::string tls_cert_file;
  std::string tls_key_file;
  bool allow_control = false;
  ReplayPage replay_page;
  int threads = 64;            // connections served at once (each open page holds one event stream)
  double event_wait_s = 10;    // an idle event stream sends a keep-alive this often
  // An event stream sends at most one event this often: the generations of a fast experiment
  // come together, a few a second, not one event per row (the page shows them as quickly).
  double event_min_interval_s = 0.25;
};

class Dashboard {
 public:
  // Sources: at most one ServiceSource and one RunsSource (`runs`, also in `sources`, for the
  // study pages); UNAVAILABLE when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<Dashboard>> Start(std::vector<std::unique_ptr<Source>> sources,
                                                          RunsSource* runs, DashboardOptions options);
  ~Dashboard();

  int port() const { return port_; }
  // Blocks until Shutdown (from another thread or a signal handler's thread).
  void Wait();
  void Shutdown();

 private:
  Dashboard() = default;
  void Routes();
  Source* Find(const std::string& id) const;

  DashboardOptions options_;
  std::vector<std::unique_ptr<Source>> sources_;
  RunsSource* runs_ = nullptr;
  std::unique_ptr<httplib::Server> http_;
  std::thread listener_;
  int port_ = 0;
  absl::Mutex mu_;
  // Replay pages by experiment id, with the id of the best pair they show: re-simulated once.
  std::map<std::string, std::pair<std::uint64_t, std::string>> replays_ ABSL_GUARDED_BY(mu_);
};

}  // namespace coevo::dashboard
