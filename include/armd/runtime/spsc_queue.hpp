// Bounded lock-free single-producer/single-consumer queue of trivially copyable records.
// Storage is allocated once in the constructor; push and pop never allocate, lock or block.
// The producer (control cycle) only uses tryPush, which counts a drop when the queue is full.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>

namespace armd {

inline constexpr std::size_t kCacheLine = 64;

template <typename T>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "queue records must be trivially copyable");

 public:
  // Holds up to `capacity` records.
  explicit SpscQueue(std::size_t capacity)
      : slots_(capacity + 1), buffer_(std::make_unique<T[]>(capacity + 1)) {}

  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  // Producer side. Returns false (and counts a drop) if the queue is full.
  bool tryPush(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = head + 1 == slots_ ? 0 : head + 1;
    if (next == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (next == tail_cache_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    buffer_[head] = value;
    head_.store(next, std::memory_order_release);
    return true;
  }

  // Consumer side. Returns false if the queue is empty.
  bool tryPop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = buffer_[tail];
    tail_.store(tail + 1 == slots_ ? 0 : tail + 1, std::memory_order_release);
    return true;
  }

  bool empty() const noexcept {
    return head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_acquire);
  }
  std::size_t capacity() const noexcept { return slots_ - 1; }
  // Records waiting (exact from either side when the other is idle; a snapshot otherwise).
  std::size_t sizeApprox() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return head >= tail ? head - tail : head + slots_ - tail;
  }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

  // Byte offsets of the members, for the layout test (false sharing between the threads).
  struct Layout {
    std::size_t slots, buffer, head, tail_cache, tail, head_cache, dropped, size;
  };
  static constexpr Layout layout() noexcept {
    return {offsetof(SpscQueue, slots_),      offsetof(SpscQueue, buffer_), offsetof(SpscQueue, head_),
            offsetof(SpscQueue, tail_cache_), offsetof(SpscQueue, tail_),   offsetof(SpscQueue, head_cache_),
            offsetof(SpscQueue, dropped_),    sizeof(SpscQueue)};
  }

 private:
  const std::size_t slots_;
  std::unique_ptr<T[]> buffer_;
  // Producer's line: its index and its cached copy of the consumer's.
  alignas(kCacheLine) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_ = 0;
  // Consumer's line.
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_ = 0;
  alignas(kCacheLine) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace armd
