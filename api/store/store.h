// Durable storage of experiments behind one interface (docs/SERVICE.md, "Durability"): the spec, the state,
// the co-evolution's checkpoint at generation boundaries and every acknowledged tell since. The
// registry (registry.h) is its user; SqliteStore (sqlite_store.h) is the embedded default. Every
// store passes the conformance suite of tests/api/store/store_conformance.h, one test per clause below.
//
// Records. A stored experiment is a StoredExperiment: its id and creation number, given by
// Create; its spec, owner and creation time, fixed by Create; its state, status message and server_driven flag,
// as last committed; and at most one checkpoint, the latest committed. Its tells are StoredTells, each
// with a seq (the registry numbers them 1, 2, ... in the order it acknowledged them) and the id of
// the pair it evaluated; within an experiment no two tells share a seq, nor a pair id. The store
// gives these no meaning: it checks neither states nor a checkpoint's after_seq against the tells.
// Specs, checkpoints and evaluations round-trip bit for bit, at any size up to 64 MiB each; a
// status message and an owner are UTF-8 text without NUL.
//
// History. A checkpoint's history (a row per generation and population) only grows: each
// checkpoint committed to an experiment has the rows of the one it replaces, in the same order,
// and maybe more after them. A committed Checkpoint may leave out the rows the store holds
// already: its state.history holds the rows from `history_from` on (0: all of them), and the
// store keeps them apart from the rest of the state and writes only the new ones, so that a
// checkpoint costs its population, not its generations so far. LoadAll gives the whole history
// back in state.history (history_from 0). A commit whose checkpoint starts its rows past those
// stored, or ends them before, fails whole with FAILED_PRECONDITION.
//
// Ids. Create names an experiment with a fresh NewExperimentId() ("exp-" and 96 random bits in
// hex, experiment_id.h) and sets its `created` to N, where N is 1 for the first experiment on
// fresh storage and then greater than every N given before on the same storage, deleted
// experiments and earlier sessions included. An id is never the id of another stored experiment,
// and 96 random bits make one that repeats a deleted experiment's unlikely beyond concern (below
// 1e-10 among a billion ids), so a client holding the id of a deleted experiment meets NOT_FOUND,
// never another experiment. Ids are unordered and say nothing of each other: `created` alone is
// the creation order. (Experiments stored by an earlier version keep their ids, "exp-N".)
//
// Atomicity and durability. Each call that changes something (Create, Commit, Delete) is one
// transaction: when it returns OK, all of it is durable (for a store on disk, on the disk: a crash
// or a power cut afterwards loses none of it); when it fails, or the process dies before it
// returns, none of it is stored. A load sees all of a change or nothing of it.
//
// Known experiments. A store knows the experiments it created and those its latest LoadAll
// returned, until it deletes them. Commit wants a known experiment: a store opened on storage
// that already holds experiments must LoadAll before it commits to one of them, as Registry::Open
// does. LoadTells and Delete take any id.
//
// Errors. A failed call changes nothing.
//  - NOT_FOUND: Commit to an experiment the store does not know (never created, deleted, or from
//    an earlier session and not loaded yet), whatever the commit brings.
//  - DATA_LOSS: a stored record that does not parse (LoadAll, LoadTells).
//  - UNAVAILABLE: the storage failed: it cannot be opened, read or written, or stayed busy too long.
//  - A commit with a tell whose seq or pair id is already stored for the experiment (or repeated
//    in the commit) fails whole; the registry never sends one (SqliteStore says UNAVAILABLE).
//  - FAILED_PRECONDITION: a commit whose checkpoint's history rows start past the stored ones
//    (history_from) or end before them.
//  - No error: LoadTells of an id without an experiment (no tells); Delete of one (nothing to do).
//
// Threads. Every method may be called from several threads at once (the registry commits from its
// committer thread while request threads create, delete and reload experiments): the store
// serializes them, and each call sees every change that returned OK before it began. A store owns
// its storage: no two stores, in one process or two, use the same storage at once.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/sim.pb.h"

namespace coevo::api {

struct StoredTell {
  std::int64_t seq = 0;  // order of acknowledgement within the experiment, from 1
  std::uint64_t pair_id = 0;
  v1::Evaluation evaluation;
};

struct Checkpoint {
  std::int64_t after_seq = 0;  // the state includes every tell up to this one
  v1::CoevolutionState state;  // its history: the rows from history_from on ("History" above)
  std::int64_t history_from = 0;
};

struct StoredExperiment {
  std::string id;
  std::int64_t created = 0;  // creation order
  v1::ExperimentSpec spec;   // resolved
  std::string owner;         // the name of the token that created it; empty: nobody's
  double created_unix_s = 0; // when it was created (the registry's clock); 0: stored before this field
  v1::ExperimentState state = v1::CREATED;
  std::string status_message;
  bool server_driven = false;  // a Run drives it: resumed by the server after a restart
  std::optional<Checkpoint> checkpoint;
};

class ExperimentStore {
 public:
  virtual ~ExperimentStore() = default;

  // Stores a new experiment (its spec, owner, state, status message and server_driven) and sets
  // its id (a fresh NewExperimentId()) and `created`. A checkpoint in `*experiment` is not stored:
  // the first one comes with a Commit. On error nothing is stored and the id and `created` are
  // unspecified.
  virtual absl::Status Create(StoredExperiment* experiment) = 0;

  // Every stored experiment, in creation order, each as last committed and with its latest
  // checkpoint (none until a commit brought one). The store knows them all from then on.
  virtual absl::StatusOr<std::vector<StoredExperiment>> LoadAll() = 0;

  // The tells of `id` whose seq is greater than `after_seq`, in increasing seq whatever the order
  // they were committed in. None (and OK) for an id without an experiment.
  virtual absl::StatusOr<std::vector<StoredTell>> LoadTells(const std::string& id, std::int64_t after_seq) = 0;

  // One transaction for the known experiment `id`: adds `tells`; replaces the stored checkpoint
  // with `checkpoint` when there is one (else keeps it); sets the state, the status message and
  // server_driven. A commit that brings no tell, no checkpoint and the values already stored
  // changes nothing and is OK. OK means durable.
  virtual absl::Status Commit(const std::string& id, const std::vector<StoredTell>& tells,
                              const std::optional<Checkpoint>& checkpoint, v1::ExperimentState state,
                              const std::string& status_message, bool server_driven) = 0;

  // Removes the experiment `id`, its tells and its checkpoint, in one transaction; OK when there
  // is no such experiment. Its id is not given again.
  virtual absl::Status Delete(const std::string& id) = 0;

  // The bytes the storage holds now, for the server's bound on it (--max-db-mb): it grows with
  // the records committed (whatever the store's unit of allocation, committing 10000 tells to an
  // experiment makes it larger), and space a Delete frees counts as free again once the store can
  // reuse it. UNAVAILABLE when the storage cannot be read.
  virtual absl::StatusOr<std::uint64_t> SizeBytes() = 0;
};

// Opens the store a server keeps its experiments in, from `coevo serve --db`'s argument: the seam
// where a store back end is chosen (ServeOptions::stores, which defaults to SQLite's,
// DefaultStoreFactory() in sqlite_store.h: this interface links no store).
using StoreFactory = std::function<absl::StatusOr<std::unique_ptr<ExperimentStore>>(const std::string& location)>;

// A store as `coevo serve --store NAME` offers it. Each store's own files define the function that
// gives its row (SqliteBackend()); its library's `coevo_store_backend(...)` call
// (cmake/CoevoTables.cmake) adds it to the CLI's table.
struct StoreBackendInfo {
  const char* name;
  const char* description;  // --store's help: what --db names for it
  StoreFactory (*factory)();
};

}  // namespace coevo::api
