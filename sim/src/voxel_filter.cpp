// PCL stays in this unit.
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

#include "muons/error.hpp"
#include "virtual_lidar.hpp"

namespace muons::sim {

PointList voxel_filter(const PointList& points, double voxel) {
  if (!(voxel > 0)) throw InputError("voxel", "must be > 0");
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  in->points.reserve(points.size());
  for (const Point& p : points) in->points.emplace_back(p.x(), p.y(), p.z());
  in->width = static_cast<uint32_t>(in->points.size());
  in->height = 1;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(in);
  const float v = static_cast<float>(voxel);
  grid.setLeafSize(v, v, v);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  PointList result;
  result.reserve(out.size());
  for (const auto& p : out.points) result.emplace_back(p.x, p.y, p.z);
  return result;
}

}  // namespace muons::sim
