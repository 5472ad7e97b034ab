#include "api/service/threads.h"

#include <pthread.h>

#include <thread>
#include <utility>

namespace coevo::api {
namespace {

class StdThread final : public ThreadSource::Thread {
 public:
  explicit StdThread(std::thread thread) : thread_(std::move(thread)) {}
  ~StdThread() override { Join(); }
  void Join() override {
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::thread thread_;
};

class StdSource final : public ThreadSource {
 public:
  std::unique_ptr<Thread> Start(const std::string& name, std::function<void()> body) const override {
    return std::make_unique<StdThread>(std::thread([name = name.substr(0, 15), body = std::move(body)] {
      pthread_setname_np(pthread_self(), name.c_str());  // Linux takes 15 characters and the NUL
      body();
    }));
  }
};

}  // namespace

const ThreadSource* StdThreads() {
  static const StdSource source;
  return &source;
}

}  // namespace coevo::api
