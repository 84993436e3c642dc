#include "index_peers.hpp"

#include <nanoflann.hpp>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <chrono>

#include "muons/column_grid.hpp"
#include "muons/random.hpp"

namespace muons::bench {
namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

struct NanoCloud {
  const PointList& pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};

}  // namespace

std::vector<IndexTiming> compare_indexes(const PointList& points, float radius, std::size_t queries, uint64_t seed) {
  Rng rng(seed);
  PointList q;
  for (std::size_t i = 0; i < queries; ++i) q.push_back(points[rng.index(points.size())]);
  std::vector<IndexTiming> out;
  const float r2 = radius * radius;

  {  // ours: column grid, sphere = box query with a z band, then the 3D distance
    IndexTiming t{"column grid (muons)"};
    auto t0 = Clock::now();
    ColumnGrid grid(points, radius);
    auto t1 = Clock::now();
    std::size_t total = 0;
    for (const Point& c : q) {
      grid.for_each_in_box(c.x() - radius, c.y() - radius, c.x() + radius, c.y() + radius, c.z() - radius,
                           c.z() + radius, [&](uint32_t k) { total += (grid.points()[k] - c).squaredNorm() <= r2; });
    }
    auto t2 = Clock::now();
    t.build_ms = ms(t0, t1);
    t.query_us = 1000 * ms(t1, t2) / queries;
    t.mean_neighbours = static_cast<double>(total) / queries;
    out.push_back(t);
  }
  {  // nanoflann kd-tree
    IndexTiming t{"nanoflann kd-tree"};
    NanoCloud cloud{points};
    using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, NanoCloud>, NanoCloud, 3>;
    auto t0 = Clock::now();
    Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    auto t1 = Clock::now();
    std::size_t total = 0;
    std::vector<std::pair<unsigned int, float>> matches;
    nanoflann::SearchParams params;
    params.sorted = false;
    for (const Point& c : q) total += tree.radiusSearch(c.data(), r2, matches, params);
    auto t2 = Clock::now();
    t.build_ms = ms(t0, t1);
    t.query_us = 1000 * ms(t1, t2) / queries;
    t.mean_neighbours = static_cast<double>(total) / queries;
    out.push_back(t);
  }
  {  // PCL KdTreeFLANN
    IndexTiming t{"PCL KdTreeFLANN"};
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    cloud->points.reserve(points.size());
    for (const Point& p : points) cloud->points.emplace_back(p.x(), p.y(), p.z());
    cloud->width = static_cast<uint32_t>(points.size());
    cloud->height = 1;
    auto t0 = Clock::now();
    pcl::KdTreeFLANN<pcl::PointXYZ> kd;
    kd.setSortedResults(false);
    kd.setInputCloud(cloud);
    auto t1 = Clock::now();
    std::size_t total = 0;
    std::vector<int> idx;
    std::vector<float> d2;
    for (const Point& c : q) total += kd.radiusSearch(pcl::PointXYZ(c.x(), c.y(), c.z()), radius, idx, d2);
    auto t2 = Clock::now();
    t.build_ms = ms(t0, t1);
    t.query_us = 1000 * ms(t1, t2) / queries;
    t.mean_neighbours = static_cast<double>(total) / queries;
    out.push_back(t);
  }
  return out;
}

}  // namespace muons::bench
