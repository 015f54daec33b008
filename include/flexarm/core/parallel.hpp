#pragma once
/// @file A work queue over a fixed number of threads: `fn(i)` for i = 0 … count−1, each index exactly
/// once, on at most `threads` threads (the calling thread waits). Indices are handed out in order, so a
/// slow item does not hold up the others; what each item computes must not depend on which thread runs it.
/// The first exception thrown by an item is rethrown after every thread has stopped.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace flexarm {

/// The number of threads to use when the user asked for `requested` (0: the machine's cores).
inline unsigned resolve_threads(unsigned requested) {
  return requested > 0 ? requested : std::max(1u, std::thread::hardware_concurrency());
}

/// The indices of `costs`, costliest first (equal costs in index order): the order in which to hand
/// out jobs of unequal length to a few workers (longest processing time first).
inline std::vector<std::size_t> costliest_first(const std::vector<double>& costs) {
  std::vector<std::size_t> order(costs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  return order;
}

template <class Fn>
void parallel_for(std::size_t count, unsigned threads, Fn&& fn) {
  const auto workers = static_cast<unsigned>(std::min<std::size_t>(count, std::max(1u, threads)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr first;
  std::mutex m;
  auto work = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!first) first = std::current_exception();
      }
    }
  };
  std::vector<std::future<void>> pool;
  for (unsigned w = 0; w < workers; ++w) pool.push_back(std::async(std::launch::async, work));
  for (auto& f : pool) f.get();
  if (first) std::rethrow_exception(first);
}

}  // namespace flexarm
