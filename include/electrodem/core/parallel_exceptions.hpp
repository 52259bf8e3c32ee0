#pragma once
// An exception must not leave an OpenMP region: the runtime calls std::terminate (a
// std::bad_alloc while a list was built in parallel aborted the process). A region's body
// runs through `run`, which keeps the first exception thrown by any thread; the caller
// rethrows it after the region, where it reaches the handlers above (exit 6 for memory).
#include <atomic>
#include <exception>
#include <mutex>

namespace electrodem {

class ParallelExceptions {
public:
  /// Calls f(); an exception it throws is kept (the first one), not propagated. Once one is
  /// kept, later calls do nothing: the region's remaining work is skipped.
  template <class F>
  void run(F&& f) noexcept {
    if (failed_.load(std::memory_order_relaxed)) return;
    try {
      f();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!first_) first_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
  /// Whether an exception was kept (after a barrier, every thread sees it).
  bool failed() const { return failed_.load(std::memory_order_relaxed); }
  /// After the region: throws the kept exception, if any.
  void rethrow() {
    if (first_) std::rethrow_exception(first_);
  }

private:
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::exception_ptr first_;
};

} // namespace electrodem
