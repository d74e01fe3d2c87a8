// ThreadPool: every chunk runs once per Run, exceptions reach the caller, destruction never hangs,
// a worker that fails to start leaves no running thread behind, and the thread count is capped.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "hapticsim/common/thread_pool.hpp"

namespace hapticsim {
namespace {

using hapticsim::testing::ExpectInvalid;

TEST(ThreadPool, RunsEveryChunkOncePerRun) {
  ThreadPool pool(4);
  EXPECT_EQ(pool.num_threads(), 4);
  std::vector<int> count(4, 0);
  for (int run = 0; run < 50; ++run) {
    pool.Run([&](int c) { ++count[static_cast<size_t>(c)]; });
  }
  for (int c = 0; c < 4; ++c) EXPECT_EQ(count[static_cast<size_t>(c)], 50) << "chunk " << c;
}

TEST(ThreadPool, ChunkZeroRunsOnTheCaller) {
  ThreadPool pool(3);
  std::thread::id chunk0;
  std::vector<std::thread::id> ids(3);
  pool.Run([&](int c) { ids[static_cast<size_t>(c)] = std::this_thread::get_id(); });
  EXPECT_EQ(ids[0], std::this_thread::get_id());
  EXPECT_NE(ids[1], std::this_thread::get_id());
  EXPECT_NE(ids[2], std::this_thread::get_id());
  EXPECT_NE(ids[1], ids[2]);
}

TEST(ThreadPool, SingleThreadRunsOnTheCallerOnly) {
  ThreadPool pool(1);
  int calls = 0;
  pool.Run([&](int c) {
    EXPECT_EQ(c, 0);
    ++calls;
  });
  EXPECT_EQ(calls, 1);
}

TEST(ThreadPool, WorkerExceptionReachesTheCallerAndThePoolStaysUsable) {
  ThreadPool pool(4);
  std::atomic<int> finished{0};
  try {
    pool.Run([&](int c) {
      finished.fetch_add(1);
      if (c == 2) throw std::runtime_error("chunk 2 failed");
      if (c == 3) throw std::logic_error("chunk 3 failed");
    });
    FAIL() << "expected the worker's exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "chunk 2 failed");  // the lowest throwing chunk
  }
  EXPECT_EQ(finished.load(), 4);  // every chunk still ran to its end
  // The next run starts clean: no stale exception.
  std::atomic<int> calls{0};
  pool.Run([&](int) { calls.fetch_add(1); });
  EXPECT_EQ(calls.load(), 4);
}

TEST(ThreadPool, CallerExceptionIsRethrownAfterTheWorkersFinish) {
  ThreadPool pool(3);
  std::atomic<int> workers_done{0};
  EXPECT_THROW(pool.Run([&](int c) {
    if (c == 0) throw std::invalid_argument("caller chunk");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    workers_done.fetch_add(1);
  }),
               std::invalid_argument);
  EXPECT_EQ(workers_done.load(), 2);
}

TEST(ThreadPool, DestructionWithWorkersNotYetWaitingDoesNotHang) {
  // Workers may still be starting (not yet waiting for work) when the pool goes away.
  for (int i = 0; i < 200; ++i) {
    ThreadPool pool(4);
  }
}

TEST(ThreadPool, DestructionRightAfterARunDoesNotHangOrLoseWork) {
  // Workers may still be finishing their bookkeeping of the last run when the pool goes away; the
  // run's work is complete when Run returns.
  for (int i = 0; i < 100; ++i) {
    std::atomic<int> calls{0};
    {
      ThreadPool pool(4);
      pool.Run([&](int) { calls.fetch_add(1); });
      EXPECT_EQ(calls.load(), 4);
    }
    EXPECT_EQ(calls.load(), 4);
  }
}

TEST(ThreadPool, DestructionAfterAFailedRunJoinsEveryWorker) {
  auto pool = std::make_unique<ThreadPool>(4);
  EXPECT_THROW(pool->Run([](int c) {
    if (c != 0) throw std::runtime_error("worker");
  }),
               std::runtime_error);
  pool.reset();  // must return
}

// A thread factory that starts the first `ok` workers and then fails as std::thread does when the
// system is out of threads.
struct FailingFactory {
  int ok;
  std::shared_ptr<std::atomic<int>> started = std::make_shared<std::atomic<int>>(0);
  std::shared_ptr<std::atomic<int>> exited = std::make_shared<std::atomic<int>>(0);

  std::thread operator()(std::function<void()> body) const {
    if (started->load() >= ok) {
      throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again), "thread creation");
    }
    started->fetch_add(1);
    auto done = exited;
    return std::thread([body = std::move(body), done] {
      body();
      done->fetch_add(1);
    });
  }
};

TEST(ThreadPool, FailedStartStopsAndJoinsTheStartedWorkersThenRethrows) {
  for (int k = 0; k < 5; ++k) {
    FailingFactory factory{k};
    try {
      ThreadPool pool(6, factory);
      FAIL() << "expected the factory's error at worker " << k + 1;
    } catch (const std::system_error& e) {
      EXPECT_EQ(e.code(), std::make_error_code(std::errc::resource_unavailable_try_again));
    }
    // Every started worker has returned from its body (joined, not detached or left waiting).
    EXPECT_EQ(factory.started->load(), k);
    EXPECT_EQ(factory.exited->load(), k);
  }
}

TEST(ThreadPool, InjectedFactoryStartsEveryWorker) {
  FailingFactory factory{3};
  {
    ThreadPool pool(4, factory);
    std::atomic<int> calls{0};
    pool.Run([&](int) { calls.fetch_add(1); });
    EXPECT_EQ(calls.load(), 4);
  }
  EXPECT_EQ(factory.exited->load(), 3);
}

TEST(ThreadPool, ThreadCountIsCapped) {
  const int cap = ThreadPool::MaxThreads();
  EXPECT_GE(cap, 64);
  EXPECT_GE(cap, 4 * static_cast<int>(std::thread::hardware_concurrency()));
  ExpectInvalid([] { ThreadPool pool(0); }, "num_threads");
  ExpectInvalid([] { ThreadPool pool(-3); }, "got -3");
  ExpectInvalid([&] { ThreadPool pool(cap + 1); }, "num_threads: must be in [1, " + std::to_string(cap) + "]");
  ExpectInvalid([&] { ThreadPool::CheckThreadCount(cap + 1); }, "got " + std::to_string(cap + 1));
  EXPECT_NO_THROW(ThreadPool::CheckThreadCount(cap));
}

}  // namespace
}  // namespace hapticsim
