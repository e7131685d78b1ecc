#pragma once
// A minimal fork-join loop. Work is identified by chunk index and every chunk writes only its own
// output, so results are the same for any thread count (the determinism Surf promises).

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace gridlight::surf_detail {

// Calls fn(chunk) for every chunk in [0, n_chunks), on up to `threads` threads including the
// caller's. The first exception thrown by any chunk is rethrown here after all threads stop.
template <class Fn>
void parallel_chunks(int n_chunks, int threads, Fn&& fn) {
  const int workers = std::max(1, std::min(threads, n_chunks));
  if (workers <= 1) {
    for (int c = 0; c < n_chunks; ++c) fn(c);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&]() {
    for (int c = next++; c < n_chunks; c = next++) {
      try {
        fn(c);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace gridlight::surf_detail
