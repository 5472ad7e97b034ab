// Evaluations on MPI ranks (`mpirun -np N coevo run --evaluator mpi ...`): rank 0 runs the
// optimizers and hands pairs out; every other rank evaluates them with its own oneTBB threads
// (a LocalEvaluator) and sends the evaluations back. A rank that finishes gets the next pairs
// (costs differ by 3x between robots and pairs), and results are written back by index, so the
// output is bit-identical to one process for any number of ranks and threads.
//
// Messages (MPI_COMM_WORLD, tags below), each a protobuf-delimited stream:
//   rank 0 -> worker, kTagWork:   first index, Configuration, SimulationParams, EvaluationPair...
//   worker -> rank 0, kTagResult: first index, status code, message, Evaluation...
//   worker -> rank 0, kTagHello:  its thread count (once, at start)
//   rank 0 -> worker, kTagStop:   end of the job
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/statusor.h"
#include "eval/evaluator.h"

namespace coevo::eval {

// The process's MPI session, started once by the program (MpiSession::Start in main) before
// anything else, when it was launched by mpirun or srun; finalized at exit.
class MpiSession {
 public:
  // Initializes MPI when the environment says this process is one rank of an MPI job; nullptr
  // (and nothing initialized) when it is not.
  static MpiSession* Start(int* argc, char*** argv);
  static MpiSession* Current();  // the started session, or nullptr
  ~MpiSession();                 // stops the workers (rank 0) and finalizes MPI
  int rank() const { return rank_; }
  int size() const { return size_; }
  // A worker rank's life: evaluate what rank 0 sends until it says stop. Returns the exit code.
  int RunWorker();

 private:
  MpiSession(int rank, int size) : rank_(rank), size_(size) {}
  friend class MpiEvaluator;
  int rank_;
  int size_;
  std::vector<int> worker_threads_;  // rank 0: each worker's thread count, once they said hello
  std::mutex mu_;                    // rank 0: one batch at a time on the ranks
};

// Rank 0's evaluators on the worker ranks; an error when this process is not rank 0 of an MPI
// job with at least one worker.
EvaluatorFactory MpiEvaluatorFactory();

// `--evaluator mpi`: MpiEvaluatorFactory(), usable in rank 0 of an MPI job with worker ranks.
EvaluatorBackendInfo MpiBackend();

}  // namespace coevo::eval
