#pragma once
// A monotone bucket queue on real keys (Dial 1969): keys fall into buckets of a fixed width and
// the buckets form a ring, so pushes and pops are O(1). Items within one bucket come out last
// in, first out, not in key order; a search on it must tolerate that (see AStarPlanner).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace explore::nav {

template <typename Value>
class BucketQueue {
 public:
  /// Empties the queue. Keys are measured from key0 in buckets of bucket_width; every key pushed
  /// must be less than max_key_step above the key of the last pop (the ring spans that much).
  void Reset(double key0, double bucket_width, double max_key_step) {
    key0_ = key0;
    inv_width_ = 1.0 / bucket_width;
    size_t ring = 1;
    while (ring < static_cast<size_t>(std::ceil(max_key_step * inv_width_)) + 2) ring *= 2;
    if (ring_.size() != ring) ring_.assign(ring, {});
    for (auto& b : ring_) b.clear();
    mask_ = static_cast<int64_t>(ring) - 1;
    current_ = 0;
    size_ = 0;
  }
  bool empty() const { return size_ == 0; }

  /// Bucket index of a key (0 for key0).
  int64_t BucketOf(double key) const { return static_cast<int64_t>((key - key0_) * inv_width_); }

  /// Adds an item. A key below the current bucket (rounding) goes into the current bucket.
  void push(double key, const Value& value) {
    const int64_t b = std::max(BucketOf(key), current_);
    ring_[b & mask_].push_back(value);
    ++size_;
  }

  /// Removes an item of the lowest non-empty bucket and stores that bucket's index.
  Value pop(int64_t* bucket) {
    while (ring_[current_ & mask_].empty()) ++current_;
    std::vector<Value>& b = ring_[current_ & mask_];
    const Value v = b.back();
    b.pop_back();
    --size_;
    *bucket = current_;
    return v;
  }

 private:
  std::vector<std::vector<Value>> ring_;
  int64_t mask_ = 0, current_ = 0;
  size_t size_ = 0;
  double key0_ = 0.0, inv_width_ = 1.0;
};

}  // namespace explore::nav
