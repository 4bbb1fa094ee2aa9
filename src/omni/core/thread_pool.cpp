#include "omni/core/thread_pool.hpp"

#include <algorithm>
#include <memory>
#include <utility>

namespace omni {
namespace {
std::size_t g_shared_size = 0;
}

ThreadPool::ThreadPool(std::size_t threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  for (std::size_t i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

ThreadPool& ThreadPool::shared() {
  static ThreadPool pool(g_shared_size);
  return pool;
}

void ThreadPool::set_shared_size(std::size_t threads) { g_shared_size = threads; }

void ThreadPool::run_chunks() {
  for (;;) {
    std::size_t chunk;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (next_chunk_ >= num_chunks_) return;
      chunk = next_chunk_++;
    }
    const std::size_t n = end_ - begin_;
    const std::size_t b = begin_ + n * chunk / num_chunks_;
    const std::size_t e = begin_ + n * (chunk + 1) / num_chunks_;
    try {
      if (b < e) (*job_)(b, e);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (--pending_ == 0) done_.notify_all();
  }
}

void ThreadPool::worker_loop() {
  std::size_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    run_chunks();
  }
}

void ThreadPool::parallel_for(std::size_t begin, std::size_t end,
                              const std::function<void(std::size_t, std::size_t)>& fn,
                              std::size_t chunks) {
  if (end <= begin) return;
  if (chunks == 0) chunks = size();
  chunks = std::min(chunks, end - begin);
  if (chunks <= 1 || workers_.empty()) {
    fn(begin, end);
    return;
  }
  std::lock_guard<std::mutex> call_lock(call_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    begin_ = begin;
    end_ = end;
    num_chunks_ = chunks;
    next_chunk_ = 0;
    pending_ = chunks;
    error_ = nullptr;
    ++generation_;
  }
  wake_.notify_all();
  run_chunks();
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return pending_ == 0; });
  job_ = nullptr;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace omni
