// The pipeline's worker thread: one job at a time beside its owner, errors handed back.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>

#include "hulltrack/error.hpp"
#include "pipeline/worker.hpp"

namespace hulltrack {
namespace {

TEST(Worker, RunsEachJobOnItsOwnThreadAndWaitReturnsWhenItIsDone) {
  detail::Worker worker;
  worker.wait();  // nothing handed over yet: returns at once
  std::atomic<int> done{0};
  std::thread::id ran_on;
  for (int k = 1; k <= 3; ++k) {
    worker.start([&] {
      ran_on = std::this_thread::get_id();
      done.fetch_add(1);
    });
    worker.wait();
    EXPECT_EQ(done.load(), k);
    EXPECT_NE(ran_on, std::this_thread::get_id());
  }
}

TEST(Worker, RethrowsWhatTheJobThrewOnceAndStaysUsable) {
  detail::Worker worker;
  worker.start([] { throw std::runtime_error("tracker failed"); });
  EXPECT_THROW(worker.wait(), std::runtime_error);
  worker.wait();  // the error was handed over once
  bool ran = false;
  worker.start([&] { ran = true; });
  worker.wait();
  EXPECT_TRUE(ran);
}

TEST(Worker, RefusesASecondJobWhileOneIsRunning) {
  detail::Worker worker;
  std::atomic<bool> release{false};
  worker.start([&] {
    while (!release.load()) std::this_thread::yield();
  });
  EXPECT_THROW(worker.start([] {}), Error);
  release = true;
  worker.wait();
}

}  // namespace
}  // namespace hulltrack
