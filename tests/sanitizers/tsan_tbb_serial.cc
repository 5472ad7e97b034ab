// ThreadSanitizer and Debian's oneTBB: in a TSan build, TBB runs every task on the thread that
// started it.
//
// TBB hands a task to a worker thread, and back, inside libtbb, which is not built with
// -fsanitize=thread, through atomics TSan cannot see; its task objects (start_for, blocked_range,
// the wait context on the caller's stack) are templates of its headers, compiled into coevo and
// watched, so every parallel_for would be reported as races between a task's creation, its run
// and the caller's stack after it. The threads the TSan stage is about are the service's own
// (gRPC's handlers, the committer, the drivers, the Evaluate executor), which the service and
// registry tests run; the parallelism inside one batch of evaluations is TBB's and gives the same
// results on any number of threads (tests/engine/eval). This file, linked into every test program
// of a TSan build with tsan_absl_sync.cc, allows TBB one thread for the whole program.
#include <tbb/global_control.h>

namespace {

const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);

}  // namespace
