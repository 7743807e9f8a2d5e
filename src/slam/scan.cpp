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

namespace {

// The mean point of each run of equal cells in sorted keys, in key order.
template <typename Key, typename CellOf, typename IndexOf>
std::vector<Eigen::Vector2f> MeansPerCell(const std::vector<Key>& sorted, CellOf cell_of,
                                          IndexOf index_of,
                                          const std::vector<Eigen::Vector2f>& points_m) {
  std::vector<Eigen::Vector2f> out;
  for (size_t i = 0; i < sorted.size();) {
    const uint64_t cell = cell_of(sorted[i]);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    size_t j = i;
    for (; j < sorted.size() && cell_of(sorted[j]) == cell; ++j) {
      sum += points_m[index_of(sorted[j])].template cast<double>();
    }
    out.push_back((sum / static_cast<double>(j - i)).cast<float>());
    i = j;
  }
  return out;
}

}  // namespace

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
  constexpr int kIndexBits = 22;
  if (points_m.size() < (size_t{1} << kIndexBits)) {
    // One integer per point, the cell above its index: a plain integer sort groups the cells in
    // (y, x) order with each cell's points in input order (twice as fast as sorting pairs).
    std::vector<uint64_t> keys(points_m.size());
    for (size_t i = 0; i < points_m.size(); ++i) {
      keys[i] = (cell_key(points_m[i]) << kIndexBits) | i;
    }
    std::sort(keys.begin(), keys.end());
    const uint64_t mask = (uint64_t{1} << kIndexBits) - 1;
    return MeansPerCell(
        keys, [](uint64_t k) { return k >> kIndexBits; }, [mask](uint64_t k) { return k & mask; },
        points_m);
  }
  std::vector<std::pair<uint64_t, size_t>> keyed(points_m.size());
  for (size_t i = 0; i < points_m.size(); ++i) keyed[i] = {cell_key(points_m[i]), i};
  std::sort(keyed.begin(), keyed.end());
  using Keyed = std::pair<uint64_t, size_t>;
  return MeansPerCell(
      keyed, [](const Keyed& k) { return k.first; }, [](const Keyed& k) { return k.second; },
      points_m);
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
