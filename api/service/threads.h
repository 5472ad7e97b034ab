// Where the service starts its threads: the commit log's committer, the engine workers of
// Evaluate, and each server-driven run's driver. Injected as the clock is (LevelDB's
// Env::StartThread): a server takes StdThreads(), which starts a std::thread named for its job
// (coevo-commit, coevo-engine, coevo-driver: what `top -H` and gdb show); a test or an embedding
// system gives its own, to count, name or place them. No result depends on which thread runs what.
#pragma once

#include <functional>
#include <memory>
#include <string>

namespace coevo::api {

class ThreadSource {
 public:
  // A started thread; destroying one that was not joined joins it.
  class Thread {
   public:
    virtual ~Thread() = default;
    virtual void Join() = 0;  // returns once the body has returned; once
  };
  virtual ~ThreadSource() = default;
  // Runs `body` on a thread of its own, from now. `name` says what it does (at most 15
  // characters are shown). Safe from any thread.
  virtual std::unique_ptr<Thread> Start(const std::string& name, std::function<void()> body) const = 0;
};

// std::threads, named; lives as long as the process.
const ThreadSource* StdThreads();

}  // namespace coevo::api
