#include "eval/mpi_evaluator.h"

#include <mpi.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <string>
#include <thread>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include "absl/strings/str_cat.h"
#include "eval/local_evaluator.h"
#include "sim/params.h"

namespace coevo::eval {
namespace {

constexpr int kTagWork = 1;
constexpr int kTagResult = 2;
constexpr int kTagHello = 3;
constexpr int kTagStop = 4;

using google::protobuf::io::ArrayInputStream;
using google::protobuf::io::CodedInputStream;
using google::protobuf::io::CodedOutputStream;
using google::protobuf::io::StringOutputStream;
using google::protobuf::util::ParseDelimitedFromCodedStream;
using google::protobuf::util::SerializeDelimitedToCodedStream;

MpiSession* current = nullptr;

void WriteString(CodedOutputStream& out, const std::string& s) {
  out.WriteVarint32(static_cast<std::uint32_t>(s.size()));
  out.WriteString(s);
}

bool ReadString(CodedInputStream& in, std::string* s) {
  std::uint32_t size = 0;
  return in.ReadVarint32(&size) && in.ReadString(s, static_cast<int>(size));
}

// Waits for a message, polling every millisecond: MPI_Probe busy-waits in Open MPI, and a rank
// that waits for seconds of simulation elsewhere must not take a core from the ones simulating.
void AwaitMessage(int source, int tag, MPI_Status* status) {
  for (;;) {
    int arrived = 0;
    MPI_Iprobe(source, tag, MPI_COMM_WORLD, &arrived, status);
    if (arrived) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// Receives one whole message with `tag` from `source` (MPI_ANY_SOURCE: whoever sends first).
std::string Receive(int source, int tag, int* from) {
  MPI_Status status;
  AwaitMessage(source, tag, &status);
  int bytes = 0;
  MPI_Get_count(&status, MPI_BYTE, &bytes);
  std::string buffer(static_cast<size_t>(bytes), '\0');
  MPI_Recv(buffer.data(), bytes, MPI_BYTE, status.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (from != nullptr) *from = status.MPI_SOURCE;
  return buffer;
}

void Send(const std::string& bytes, int dest, int tag) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

// A worker's answer to one batch: evaluations from `first` on, or the error.
std::string EvaluateBatch(const std::string& request) {
  ArrayInputStream raw(request.data(), static_cast<int>(request.size()));
  CodedInputStream in(&raw);
  in.SetTotalBytesLimit(std::numeric_limits<int>::max());
  std::uint64_t first = 0;
  v1::Configuration config;
  v1::SimulationParams params;
  std::vector<v1::EvaluationPair> pairs;
  absl::StatusOr<std::vector<v1::Evaluation>> result = absl::InternalError("malformed work message");
  if (in.ReadVarint64(&first) && ParseDelimitedFromCodedStream(&config, &in, nullptr) &&
      ParseDelimitedFromCodedStream(&params, &in, nullptr)) {
    for (;;) {
      v1::EvaluationPair pair;
      bool clean_eof = false;
      if (!ParseDelimitedFromCodedStream(&pair, &in, &clean_eof)) break;
      pairs.push_back(std::move(pair));
    }
    model::ValidationOptions validation;
    validation.max_modules = std::max(config.modules_size(), 1);  // checked on rank 0 already
    auto robot = model::RobotFromProto(config, validation);
    if (!robot.ok()) {
      result = robot.status();
    } else {
      auto evaluator = LocalEvaluator::Create(*std::move(robot), params);
      result = evaluator.ok() ? (*evaluator)->Evaluate(pairs) : evaluator.status();
    }
  }
  std::string out;
  {
    StringOutputStream raw_out(&out);
    CodedOutputStream coded(&raw_out);
    coded.WriteVarint64(first);
    coded.WriteVarint32(static_cast<std::uint32_t>(result.status().code()));
    WriteString(coded, std::string(result.status().message()));
    if (result.ok()) {
      for (const auto& e : *result) SerializeDelimitedToCodedStream(e, &coded);
    }
  }
  return out;
}

}  // namespace

// Rank 0's side (a friend of MpiSession: it takes the session's lock and worker list).
class MpiEvaluator : public Evaluator {
 public:
  MpiEvaluator(MpiSession* session, model::Robot base, v1::SimulationParams params, EvaluatorOptions options)
      : session_(session), base_(std::move(base)), params_(std::move(params)), options_(options) {
    config_ = model::RobotToProto(base_);
  }

  absl::StatusOr<std::vector<v1::Evaluation>> Evaluate(const std::vector<v1::EvaluationPair>& pairs) override {
    // As LocalEvaluator: a bad genome fails the whole batch, named by its index, before any work.
    for (size_t i = 0; i < pairs.size(); ++i) {
      if (auto s = ValidatePair(base_, pairs[i], options_.reconfiguration); !s.ok()) {
        return absl::Status(s.code(), absl::StrCat("pairs[", i, "].", s.message()));
      }
    }
    std::lock_guard<std::mutex> lock(session_->mu_);
    std::vector<int>& threads = session_->worker_threads_;
    if (threads.empty()) {  // each worker says hello once, with its thread count
      threads.assign(session_->size(), 0);
      for (int k = 1; k < session_->size(); ++k) {
        int from = 0;
        const std::string hello = Receive(MPI_ANY_SOURCE, kTagHello, &from);
        threads[from] = hello.empty() ? 1 : std::max(1, static_cast<int>(static_cast<unsigned char>(hello[0])));
      }
    }
    std::vector<v1::Evaluation> results(pairs.size());
    size_t received = 0;
    absl::Status error;
    size_t error_index = pairs.size();
    std::deque<int> idle;
    for (int w = 1; w < session_->size(); ++w) idle.push_back(w);
    size_t next = 0;
    int outstanding = 0;
    while (next < pairs.size() || outstanding > 0) {
      while (next < pairs.size() && !idle.empty()) {
        const int worker = idle.front();
        idle.pop_front();
        const size_t count = std::min(pairs.size() - next, static_cast<size_t>(threads[worker]));
        Send(WorkMessage(pairs, next, count), worker, kTagWork);
        next += count;
        ++outstanding;
      }
      int from = 0;
      const std::string reply = Receive(MPI_ANY_SOURCE, kTagResult, &from);
      --outstanding;
      idle.push_back(from);
      ArrayInputStream raw(reply.data(), static_cast<int>(reply.size()));
      CodedInputStream in(&raw);
      in.SetTotalBytesLimit(std::numeric_limits<int>::max());
      std::uint64_t first = 0;
      std::uint32_t code = 0;
      std::string message;
      if (!in.ReadVarint64(&first) || !in.ReadVarint32(&code) || !ReadString(in, &message)) {
        error = absl::InternalError(absl::StrCat("rank ", from, ": malformed result message"));
        error_index = 0;
        continue;
      }
      if (code != 0) {
        // The error of the lowest pair index, as one process would report it.
        if (first < error_index) {
          error = absl::Status(static_cast<absl::StatusCode>(code), absl::StrCat("rank ", from, ": ", message));
          error_index = first;
        }
        continue;
      }
      for (size_t i = first; i < pairs.size(); ++i) {
        bool clean_eof = false;
        if (!ParseDelimitedFromCodedStream(&results[i], &in, &clean_eof)) break;
        ++received;
      }
    }
    if (!error.ok()) return error;
    if (received != pairs.size()) {
      return absl::InternalError(absl::StrCat("the worker ranks returned ", received, " evaluations for ",
                                              pairs.size(), " pairs"));
    }
    return results;
  }

 private:
  std::string WorkMessage(const std::vector<v1::EvaluationPair>& pairs, size_t first, size_t count) const {
    std::string out;
    StringOutputStream raw(&out);
    {
      CodedOutputStream coded(&raw);
      coded.WriteVarint64(first);
      SerializeDelimitedToCodedStream(config_, &coded);
      SerializeDelimitedToCodedStream(params_, &coded);
      for (size_t i = first; i < first + count; ++i) SerializeDelimitedToCodedStream(pairs[i], &coded);
    }
    return out;
  }

  MpiSession* session_;
  model::Robot base_;
  v1::Configuration config_;
  v1::SimulationParams params_;
  EvaluatorOptions options_;
};

MpiSession* MpiSession::Start(int* argc, char*** argv) {
  // Launched as one rank of a job: Open MPI's mpirun, or a PMI launcher such as Slurm's srun.
  if (std::getenv("OMPI_COMM_WORLD_SIZE") == nullptr && std::getenv("PMI_SIZE") == nullptr &&
      std::getenv("PMIX_RANK") == nullptr) {
    return nullptr;
  }
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  current = new MpiSession(rank, size);
  return current;
}

MpiSession* MpiSession::Current() { return current; }

MpiSession::~MpiSession() {
  if (rank_ == 0) {
    std::lock_guard<std::mutex> lock(mu_);
    if (worker_threads_.empty()) {  // collect the hellos, so that no message is left unread
      for (int k = 1; k < size_; ++k) (void)Receive(MPI_ANY_SOURCE, kTagHello, nullptr);
    }
    for (int w = 1; w < size_; ++w) Send("", w, kTagStop);
  }
  MPI_Finalize();
  if (current == this) current = nullptr;
}

int MpiSession::RunWorker() {
  const int threads = std::clamp(tbb::info::default_concurrency(), 1, 255);
  Send(std::string(1, static_cast<char>(threads)), 0, kTagHello);
  for (;;) {
    MPI_Status status;
    AwaitMessage(0, MPI_ANY_TAG, &status);
    if (status.MPI_TAG == kTagStop) {
      (void)Receive(0, kTagStop, nullptr);
      return 0;
    }
    const std::string work = Receive(0, kTagWork, nullptr);
    Send(EvaluateBatch(work), 0, kTagResult);
  }
}

EvaluatorFactory MpiEvaluatorFactory() {
  return [](const model::Robot& base, const v1::SimulationParams& params,
            const EvaluatorOptions& options) -> absl::StatusOr<std::unique_ptr<Evaluator>> {
    MpiSession* session = MpiSession::Current();
    if (session == nullptr || session->rank() != 0 || session->size() < 2) {
      return absl::FailedPreconditionError(
          "--evaluator mpi: this process is not rank 0 of an MPI job with worker ranks "
          "(start it with mpirun -np N, N >= 2)");
    }
    v1::SimulationParams resolved = sim::ResolveParams(params);
    if (auto s = sim::ValidateParams(resolved); !s.ok()) return s;
    if (auto s = model::ValidateRobot(base); !s.ok()) return s;
    return std::unique_ptr<Evaluator>(new MpiEvaluator(session, base, std::move(resolved), options));
  };
}

namespace {

// Checked when --evaluator is read, not at the first evaluation: outside an MPI job with worker
// ranks a command is refused before it does any work (or writes a run directory).
absl::Status MpiWorkerRanksPresent() {
  const MpiSession* mpi = MpiSession::Current();
  if (mpi != nullptr && mpi->size() >= 2) return absl::OkStatus();
  return absl::FailedPreconditionError(
      "this process is not rank 0 of an MPI job with worker ranks (start it with mpirun -np N, N >= 2)");
}

}  // namespace

EvaluatorBackendInfo MpiBackend() {
  return {"mpi", "the worker ranks of mpirun -np N", &MpiEvaluatorFactory, &MpiWorkerRanksPresent};
}

}  // namespace coevo::eval
