// An elastic worker of the coevo service: asks pairs of a server's experiments (AskPairs, under a
// client key of its own), simulates them here and tells their distances. Any number of workers
// can come and go while an experiment runs: a pair's id and genome are fixed by the co-evolution
// and its evaluation is deterministic, so the history is the one a server-driven run writes,
// whoever evaluates which pair. A worker that dies leaves its pairs to their leases; one that
// restarts under the same key gets its pending pairs back first. While the server is unreachable
// it retries with exponential backoff (a tell is idempotent, so it is simply sent again).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "cpp/client.h"
#include "eval/local_evaluator.h"  // DefaultEvaluatorFactory(), the default back end
#include "eval/evaluator.h"

namespace coevo::client {

struct WorkerOptions {
  std::string server = "127.0.0.1:50051";
  // TLS and the token: a worker acts for the owner of the experiments it works on, with the
  // owner's token (a server with tokens lets only the owner ask and tell).
  Connection connection;
  // The experiments to work on; empty: every CREATED or RUNNING one its token may work on (the
  // others' are left once refused), listed again while idle. With ids, the worker returns once
  // each has ended (or is gone).
  std::vector<std::string> experiments;
  std::string client_key;  // empty: "worker-HOST-PID"
  int threads = 0;         // evaluation threads; 0 = all cores
  int batch = 0;           // pairs per AskPairs; 0 = 2 x the evaluation threads
  double timeout_s = 30;   // deadline of each call
  double max_backoff_s = 5;  // longest wait between retries (the first is 0.05 s, doubling)
  double give_up_s = 0;      // unreachable this long: stop with UNAVAILABLE; 0 = never
  eval::EvaluatorFactory evaluators = eval::DefaultEvaluatorFactory();
  std::function<bool()> stop;                        // polled; true: tell the batch in hand, return
  std::function<void(const std::string&)> log;       // a line per batch and per retry; may be empty
};

struct WorkerStats {
  std::uint64_t evaluations = 0;  // pairs simulated here
  std::uint64_t accepted = 0;     // of them, recorded by the server as new
  std::uint64_t dropped = 0;      // told too late (another worker's, or the experiment ended)
  std::uint64_t batches = 0;
  std::uint64_t retries = 0;      // calls repeated because the server was unreachable
  double evaluate_s = 0;          // wall time spent simulating
};

// Works until the named experiments have ended, `stop` says so, or the server has been
// unreachable for give_up_s. Errors: INVALID_ARGUMENT for bad options (the field named),
// UNAVAILABLE after give_up_s, and the server's error for a call that cannot succeed by retrying.
absl::StatusOr<WorkerStats> RunWorker(const WorkerOptions& options);

}  // namespace coevo::client
