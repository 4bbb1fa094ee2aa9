#pragma once
// A small fixed-size thread pool for data-parallel loops over rows and channels (never per pixel).
// The calling thread takes part in the work, so ThreadPool(1) runs everything inline.
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace omni {

class ThreadPool {
 public:
  // threads: total workers including the caller; 0 = std::thread::hardware_concurrency().
  explicit ThreadPool(std::size_t threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  std::size_t size() const { return workers_.size() + 1; }

  // Calls fn(begin_i, end_i) on contiguous chunks that together cover [begin, end), at most
  // `chunks` of them (0 = one per thread), and returns when all are done. The first exception
  // thrown by fn is rethrown here. Not reentrant: do not call from inside fn.
  void parallel_for(std::size_t begin, std::size_t end,
                    const std::function<void(std::size_t, std::size_t)>& fn,
                    std::size_t chunks = 0);

  // A pool shared by the library (size set once, before first use; default: hardware threads).
  static ThreadPool& shared();
  static void set_shared_size(std::size_t threads);

 private:
  void worker_loop();
  void run_chunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::size_t generation_ = 0, pending_ = 0, next_chunk_ = 0, num_chunks_ = 0;
  std::size_t begin_ = 0, end_ = 0;
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::exception_ptr error_;
  bool stop_ = false;
  std::mutex call_mutex_;
};

}  // namespace omni
