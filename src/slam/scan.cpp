#include "explore/slam/scan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace explore::slam {

PointScan PreprocessScan(const LaserScan& scan, const Pose2& sensor_in_base,
                         const ScanPreprocessOptions& options) {
  PointScan out;
  out.origin_m = Eigen::Vector2f(static_cast<float>(sensor_in_base.x),
                                 static_cast<float>(sensor_in_base.y));
  const double min_range = std::max(options.min_range_m, scan.range_min_m);
  // A sensor that reports range_max_m <= 0 gives no "no return" bound of its own.
  const double sensor_max = scan.range_max_m > 0.0 ? scan.range_max_m : INFINITY;
  const int step = std::max(1, options.decimation);
  const size_t n = scan.ranges_m.size();
  out.points_m.reserve(n / step + 1);
  for (size_t i = 0; i < n; i += step) {
    const double r = scan.ranges_m[i];
    if (std::isnan(r) || r < min_range) continue;  // also drops -inf (too close)
    const double bearing = sensor_in_base.yaw + scan.angle_min_rad + i * scan.angle_increment_rad;
    const double c = std::cos(bearing), s = std::sin(bearing);
    const bool miss = std::isinf(r) || r >= sensor_max || r > options.max_range_m;
    const double d = miss ? std::min(options.miss_range_m, options.max_range_m) : r;
    const Eigen::Vector2f p(static_cast<float>(sensor_in_base.x + c * d),
                            static_cast<float>(sensor_in_base.y + s * d));
    (miss ? out.misses_m : out.points_m).push_back(p);
  }
  return out;
}

std::vector<Eigen::Vector2f> VoxelFilter(const std::vector<Eigen::Vector2f>& points_m,
                                         double cell_size_m) {
  if (cell_size_m <= 0.0 || points_m.empty()) return points_m;
  const double inv = 1.0 / cell_size_m;
  // Cell (y, x) as 21 bits each; the offset keeps indices positive within +-2^20 cells.
  auto cell_key = [inv](const Eigen::Vector2f& p) {
    auto index = [](double v) {
      return static_cast<uint64_t>(std::clamp(std::floor(v) + 1048576.0, 0.0, 2097151.0));
    };
    return (index(p.y() * inv) << 21) | index(p.x() * inv);
  };
  // An open-addressing table from cell key to the cell's slot: one pass, no sort (the local
  // map's 50k points per keyframe made the sort the matcher's largest cost after scoring).
  size_t capacity = 16;
  while (capacity < 2 * points_m.size()) capacity *= 2;
  const int shift = 64 - __builtin_ctzll(capacity);
  std::vector<uint64_t> table(capacity, 0);  // key + 1; 0 = empty
  std::vector<uint32_t> slot_of(capacity);
  std::vector<Eigen::Vector2d> sums;
  std::vector<uint32_t> counts;
  for (const Eigen::Vector2f& p : points_m) {
    const uint64_t key = cell_key(p) + 1;
    size_t h = static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift);
    while (table[h] != 0 && table[h] != key) h = (h + 1) & (capacity - 1);
    if (table[h] == 0) {
      table[h] = key;
      slot_of[h] = static_cast<uint32_t>(sums.size());
      sums.push_back(Eigen::Vector2d::Zero());
      counts.push_back(0);
    }
    sums[slot_of[h]] += p.cast<double>();
    ++counts[slot_of[h]];
  }
  std::vector<Eigen::Vector2f> out(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) {
    out[i] = (sums[i] / static_cast<double>(counts[i])).cast<float>();
  }
  return out;
}

std::vector<Eigen::Vector2f> TransformPoints(const std::vector<Eigen::Vector2f>& points_m,
                                             const Pose2& pose) {
  const float c = static_cast<float>(std::cos(pose.yaw)), s = static_cast<float>(std::sin(pose.yaw));
  const float tx = static_cast<float>(pose.x), ty = static_cast<float>(pose.y);
  std::vector<Eigen::Vector2f> out(points_m.size());
  for (size_t i = 0; i < points_m.size(); ++i) {
    const Eigen::Vector2f& p = points_m[i];
    out[i] = Eigen::Vector2f(c * p.x() - s * p.y() + tx, s * p.x() + c * p.y() + ty);
  }
  return out;
}

}  // namespace explore::slam
