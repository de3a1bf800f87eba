#include <gtest/gtest.h>

#include <thread>

#include "armd/runtime/records.hpp"
#include "armd/runtime/spsc_queue.hpp"

namespace armd {
namespace {

TEST(SpscQueue, KeepsOrderAndReportsFullAndEmpty) {
  SpscQueue<int> q(3);
  int out = 0;
  EXPECT_TRUE(q.empty());
  EXPECT_FALSE(q.tryPop(out));
  EXPECT_TRUE(q.tryPush(1));
  EXPECT_TRUE(q.tryPush(2));
  EXPECT_TRUE(q.tryPush(3));
  EXPECT_FALSE(q.tryPush(4));  // full: dropped, counted
  EXPECT_EQ(q.dropped(), 1u);
  for (int expect : {1, 2, 3}) {
    ASSERT_TRUE(q.tryPop(out));
    EXPECT_EQ(out, expect);
  }
  EXPECT_FALSE(q.tryPop(out));
  // Wrap around many times.
  for (int n = 0; n < 1000; ++n) {
    ASSERT_TRUE(q.tryPush(n));
    ASSERT_TRUE(q.tryPop(out));
    ASSERT_EQ(out, n);
  }
}

TEST(SpscQueue, IndicesAreOnSeparateCacheLines) {
#if defined(__clang__)
  // clang (the instrumented build) with libstdc++: std::unique_ptr<T[]>, its deleter
  // [[no_unique_address]], is not standard layout there, so neither is the queue; offsetof
  // is conditionally supported (-Winvalid-offsetof) and the layout below is still checked.
#else
  static_assert(std::is_standard_layout_v<SpscQueue<ControlRecord>>);  // offsetof is defined
#endif
  static_assert(alignof(SpscQueue<ControlRecord>) >= kCacheLine);      // lines of the object are lines of memory
  static_assert(std::is_trivially_copyable_v<ControlRecord>);
  static_assert(std::is_trivially_copyable_v<ParamsRecord>);
  constexpr auto l = SpscQueue<ControlRecord>::layout();
  auto line = [](std::size_t offset) { return offset / kCacheLine; };
  // The producer's index and its cached copy of the consumer's share one line; the
  // consumer's pair another; the drop counter a third; the read-only fields (slots_,
  // buffer_) none of them.
  EXPECT_EQ(line(l.head), line(l.tail_cache));
  EXPECT_EQ(line(l.tail), line(l.head_cache));
  EXPECT_NE(line(l.head), line(l.tail));
  EXPECT_NE(line(l.dropped), line(l.head));
  EXPECT_NE(line(l.dropped), line(l.tail));
  for (std::size_t shared : {l.slots, l.buffer}) {
    EXPECT_NE(line(shared), line(l.head));
    EXPECT_NE(line(shared), line(l.tail));
  }
  EXPECT_EQ(l.size % kCacheLine, 0u);  // an array of queues would not share lines either
  SpscQueue<ControlRecord> q(4);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(&q) % kCacheLine, 0u);
}

TEST(SpscQueue, TwoThreadStressPreservesEveryRecordOrChecksum) {
  struct Rec {
    std::uint64_t seq;
    double payload[7];
  };
  SpscQueue<Rec> q(256);
  const std::uint64_t total = 2000000;
  std::uint64_t pushed_sum = 0, pushed = 0;
  std::thread producer([&] {
    for (std::uint64_t n = 0; n < total; ++n) {
      Rec r{n, {}};
      r.payload[6] = static_cast<double>(n);
      if (q.tryPush(r)) {
        pushed_sum += n;
        ++pushed;
      }
    }
  });
  std::uint64_t popped_sum = 0, popped = 0, last = 0;
  bool ordered = true;
  bool producer_done = false;
  while (true) {
    Rec r;
    if (q.tryPop(r)) {
      if (popped > 0 && r.seq <= last) ordered = false;
      if (r.payload[6] != static_cast<double>(r.seq)) ordered = false;
      last = r.seq;
      popped_sum += r.seq;
      ++popped;
    } else if (producer_done) {
      break;
    } else if (popped + q.dropped() >= total) {
      producer.join();
      producer_done = true;
    }
  }
  if (!producer_done) producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(popped, pushed);
  EXPECT_EQ(popped_sum, pushed_sum);
  EXPECT_EQ(pushed + q.dropped(), total);
}

}  // namespace
}  // namespace armd
