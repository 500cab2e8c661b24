#pragma once
// One thread that runs one job at a time beside its owner: the pipeline tracks frame i
// on it while the calling thread runs the sensor on frame i + 1. A persistent thread,
// because starting one per frame would cost a good part of a two-inch frame (2-3 ms).
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace hulltrack::detail {

class Worker {
 public:
  Worker();
  ~Worker();  // waits for the job in progress
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Hands `job` to the thread; the previous job must have been waited for.
  void start(std::function<void()> job);
  // Blocks until the job handed over last is done; rethrows what it threw. Returns at
  // once when there is none.
  void wait();

 private:
  void loop();
  std::mutex mutex_;
  std::condition_variable changed_;
  std::function<void()> job_;
  bool busy_ = false, stopping_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: starts once the members above exist
};

}  // namespace hulltrack::detail
