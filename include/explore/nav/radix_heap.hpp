#pragma once
// A monotone priority queue on 32-bit keys (radix heap, Ahuja et al. 1990): every pushed key
// must be >= the last popped one, which holds for Dijkstra and for A* with a consistent
// heuristic. Pushes are O(1) appends; each item moves down at most 32 buckets over its life.

#include <array>
#include <cstdint>
#include <vector>

namespace explore::nav {

template <typename Value>
class RadixHeap {
 public:
  void clear() {
    for (auto& b : buckets_) b.clear();
    size_ = 0;
    last_ = 0;
  }
  bool empty() const { return size_ == 0; }
  size_t size() const { return size_; }
  /// Key of the last pop (all later keys must be >= it).
  uint32_t last() const { return last_; }

  void push(uint32_t key, const Value& value) {
    buckets_[Bucket(key)].push_back({key, value});
    ++size_;
  }

  /// Removes an item with the minimum key; items with equal keys come out last in, first out.
  Value pop(uint32_t* key = nullptr) {
    if (buckets_[0].empty()) {
      size_t b = 1;
      while (buckets_[b].empty()) ++b;
      // New minimum: redistribute bucket b, whose keys now differ from it in lower bits only.
      uint32_t min_key = buckets_[b][0].key;
      for (const Item& it : buckets_[b]) min_key = it.key < min_key ? it.key : min_key;
      last_ = min_key;
      for (const Item& it : buckets_[b]) buckets_[Bucket(it.key)].push_back(it);
      buckets_[b].clear();
    }
    const Item it = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    if (key) *key = it.key;
    return it.value;
  }

 private:
  struct Item {
    uint32_t key;
    Value value;
  };
  size_t Bucket(uint32_t key) const {
    return key == last_ ? 0 : 32 - static_cast<size_t>(__builtin_clz(key ^ last_));
  }
  std::array<std::vector<Item>, 33> buckets_;
  size_t size_ = 0;
  uint32_t last_ = 0;
};

}  // namespace explore::nav
