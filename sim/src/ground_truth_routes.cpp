#include "ground_truth_routes.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

constexpr int kHeadings = 16;

// The paper's roughness on the DEM: a plane fitted (least squares) to the cells within
// `radius` of each cell, and the largest step between two of them along its normal.
std::vector<float> dem_roughness(const Heightmap& h, double radius) {
  std::vector<float> out(h.z.size(), 0.0f);
  const int r = static_cast<int>(std::floor(radius / h.resolution + 1e-9));
  const double r2 = (radius / h.resolution) * (radius / h.resolution) + 1e-9;  // in cells², the whole disc
  tbb::parallel_for(tbb::blocked_range<int>(0, h.ny), [&](const tbb::blocked_range<int>& rows) {
    std::vector<Eigen::Vector3d> nb;
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < h.nx; ++i) {
        nb.clear();
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
        for (int dj = -r; dj <= r; ++dj)
          for (int di = -r; di <= r; ++di) {
            const int a = i + di, b = j + dj;
            if (a < 0 || b < 0 || a >= h.nx || b >= h.ny || di * di + dj * dj > r2) continue;
            const Eigen::Vector3d q(di * h.resolution, dj * h.resolution, h.at(a, b));
            nb.push_back(q);
            const Eigen::Vector3d row(1, q.x(), q.y());
            A += row * row.transpose();
            rhs += row * q.z();
          }
        const Eigen::Vector3d p = A.ldlt().solve(rhs);  // z = p0 + p1 x + p2 y
        const double norm = std::sqrt(1 + p(1) * p(1) + p(2) * p(2));
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const Eigen::Vector3d& q : nb) {
          const double d = (q.z() - p(0) - p(1) * q.x() - p(2) * q.y()) / norm;
          lo = std::min(lo, d);
          hi = std::max(hi, d);
        }
        out[static_cast<std::size_t>(j) * h.nx + i] = static_cast<float>(hi - lo);
      }
  });
  return out;
}

}  // namespace

GroundTruthRoutes::GroundTruthRoutes(const Heightmap& h, const VehicleModel& vehicle, const GroundTruthOptions& o)
    : h_(h), vehicle_(vehicle), options_(o) {
  vehicle_.validate();
  if (!(o.lattice >= h.resolution && o.lattice <= 5)) throw InputError("lattice", "must be in [the DEM's resolution, 5] m");
  if (!(o.roughness_radius >= h.resolution && o.roughness_radius <= 2)) throw InputError("roughness_radius", "must be in [the DEM's resolution, 2] m");
  if (!(o.turn_cost >= 0)) throw InputError("turn_cost", "must be >= 0");
  roughness_ = dem_roughness(h, o.roughness_radius);
  const int steps[kHeadings][2] = {{1, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 1}, {-1, 2}, {-1, 1}, {-2, 1},
                                   {-1, 0}, {-2, -1}, {-1, -1}, {-1, -2}, {0, -1}, {1, -2}, {1, -1}, {2, -1}};
  for (const auto& s : steps) moves_.push_back({s[0], s[1], std::atan2(s[1], s[0]), o.lattice * std::hypot(s[0], s[1])});
  nx_ = static_cast<int>(std::floor(h.width() / o.lattice + 1e-9)) + 1;
  ny_ = static_cast<int>(std::floor(h.depth() / o.lattice + 1e-9)) + 1;
  const std::size_t states = static_cast<std::size_t>(nx_) * ny_ * kHeadings;
  pose_ok_.assign(states, 0);
  move_ok_.assign(states, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, ny_), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < nx_; ++i)
        for (int k = 0; k < kHeadings; ++k)
          pose_ok_[(static_cast<std::size_t>(j) * nx_ + i) * kHeadings + k] =
              pose_drivable(h.x0 + i * o.lattice, h.y0 + j * o.lattice, moves_[k].yaw);
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, ny_), [&](const tbb::blocked_range<int>& rows) {
    for (int j = rows.begin(); j != rows.end(); ++j)
      for (int i = 0; i < nx_; ++i)
        for (int k = 0; k < kHeadings; ++k) {
          const Move& m = moves_[k];
          const int i2 = i + m.di, j2 = j + m.dj;
          const std::size_t s = (static_cast<std::size_t>(j) * nx_ + i) * kHeadings + k;
          if (i2 < 0 || j2 < 0 || i2 >= nx_ || j2 >= ny_ || !pose_ok_[s] ||
              !pose_ok_[(static_cast<std::size_t>(j2) * nx_ + i2) * kHeadings + k])
            continue;
          const int parts = static_cast<int>(std::ceil(m.length / (o.lattice / 2) - 1e-9));
          bool ok = true;
          for (int p = 1; ok && p < parts; ++p) {
            const double f = static_cast<double>(p) / parts;
            ok = pose_drivable(h.x0 + (i + f * m.di) * o.lattice, h.y0 + (j + f * m.dj) * o.lattice, m.yaw);
          }
          move_ok_[s] = ok;
        }
  });
  // Union-find over moves and turns, in state order (the same labels everywhere).
  component_.resize(states);
  for (std::size_t s = 0; s < states; ++s) component_[s] = static_cast<uint32_t>(s);
  const auto find = [&](uint32_t s) {
    while (component_[s] != s) s = component_[s] = component_[component_[s]];
    return s;
  };
  const auto join = [&](uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) component_[std::max(a, b)] = std::min(a, b);
  };
  for (uint32_t s = 0; s < states; ++s) {
    if (!pose_ok_[s]) continue;
    const int n = static_cast<int>(s / kHeadings), k = static_cast<int>(s % kHeadings);
    if (move_ok_[s]) join(s, static_cast<uint32_t>(n + moves_[k].dj * nx_ + moves_[k].di) * kHeadings + k);
    const uint32_t next = static_cast<uint32_t>(n) * kHeadings + (k + 1) % kHeadings;
    if (pose_ok_[next]) join(s, next);
  }
  for (uint32_t s = 0; s < states; ++s) component_[s] = find(s);
}

bool GroundTruthRoutes::pose_drivable(double x, double y, double yaw) const {
  const Heightmap& h = h_;
  const double c = std::cos(yaw), s = std::sin(yaw), hl = vehicle_.length / 2, hw = vehicle_.width / 2;
  const double ex = std::abs(c) * hl + std::abs(s) * hw, ey = std::abs(s) * hl + std::abs(c) * hw;
  const int i0 = static_cast<int>(std::ceil((x - ex - h.x0) / h.resolution)), i1 = static_cast<int>(std::floor((x + ex - h.x0) / h.resolution));
  const int j0 = static_cast<int>(std::ceil((y - ey - h.y0) / h.resolution)), j1 = static_cast<int>(std::floor((y + ey - h.y0) / h.resolution));
  if (i0 < 0 || j0 < 0 || i1 >= h.nx || j1 >= h.ny) return false;  // the footprint leaves the terrain
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  float rough = 0;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const double dx = h.x(i) - x, dy = h.y(j) - y, u = c * dx + s * dy, v = -s * dx + c * dy;
      if (std::abs(u) > hl || std::abs(v) > hw) continue;
      const Eigen::Vector3d row(1, u, v);
      A += row * row.transpose();
      rhs += row * static_cast<double>(h.at(i, j));
      rough = std::max(rough, roughness_[static_cast<std::size_t>(j) * h.nx + i]);
    }
  if (A(0, 0) < 3 || rough > vehicle_.roughness_limit) return false;
  const Eigen::Vector3d p = A.ldlt().solve(rhs);  // z = p0 + p1 u + p2 v
  const double pitch = -std::atan(p(1));          // REP-103: nose down is positive
  const double roll = std::atan2(p(2), std::sqrt(1 + p(1) * p(1)));
  if (!(std::abs(roll) < vehicle_.roll_limit && pitch > vehicle_.pitch_min && pitch < vehicle_.pitch_max)) return false;
  if (vehicle_.ground_clearance > 0) {  // nothing under the footprint stands this far above its plane
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double dx = h.x(i) - x, dy = h.y(j) - y, u = c * dx + s * dy, v = -s * dx + c * dy;
        if (std::abs(u) > hl || std::abs(v) > hw) continue;
        if (h.at(i, j) - (p(0) + p(1) * u + p(2) * v) > vehicle_.ground_clearance) return false;
      }
  }
  return true;
}

int GroundTruthRoutes::node(double x, double y) const {
  const int i = static_cast<int>(std::lround((x - h_.x0) / options_.lattice));
  const int j = static_cast<int>(std::lround((y - h_.y0) / options_.lattice));
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return -1;
  return j * nx_ + i;
}

double GroundTruthRoutes::drivable_share() const {
  std::size_t n = 0;
  for (uint8_t v : pose_ok_) n += v;
  return pose_ok_.empty() ? 0.0 : static_cast<double>(n) / pose_ok_.size();
}

std::optional<double> GroundTruthRoutes::shortest_length(double sx, double sy, double gx, double gy) const {
  const int start = node(sx, sy), goal = node(gx, gy);
  if (start < 0 || goal < 0) return std::nullopt;
  // The vehicle stands at the exact start and must be able to stop at the exact goal, in some
  // heading; the lattice only joins the nodes nearest them.
  const auto drivable_somehow = [&](double x, double y) {
    for (int k = 0; k < kHeadings; ++k)
      if (pose_drivable(x, y, moves_[k].yaw)) return true;
    return false;
  };
  if (!drivable_somehow(sx, sy) || !drivable_somehow(gx, gy)) return std::nullopt;
  const double L = options_.lattice;
  const auto node_x = [&](int n) { return h_.x0 + (n % nx_) * L; };
  const auto node_y = [&](int n) { return h_.y0 + (n / nx_) * L; };
  const double links = std::hypot(sx - node_x(start), sy - node_y(start)) + std::hypot(gx - node_x(goal), gy - node_y(goal));
  if (start == goal) return links;
  const auto heuristic = [&](int n) { return std::hypot(node_x(n) - node_x(goal), node_y(n) - node_y(goal)); };
  bool same_component = false;
  for (int a = 0; a < kHeadings && !same_component; ++a)
    for (int b = 0; b < kHeadings && !same_component; ++b) {
      const uint32_t sa = static_cast<uint32_t>(start) * kHeadings + a, sb = static_cast<uint32_t>(goal) * kHeadings + b;
      same_component = pose_ok_[sa] && pose_ok_[sb] && component_[sa] == component_[sb];
    }
  if (!same_component) return std::nullopt;
  // A* over (node, heading); cost = length + turn_cost per turn step; the length is kept beside it.
  const std::size_t states = pose_ok_.size();
  std::vector<double> cost(states, std::numeric_limits<double>::infinity()), length(states, 0);
  using Entry = std::pair<double, uint32_t>;  // (f, state): ties broken by the state's index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  for (int k = 0; k < kHeadings; ++k) {
    const uint32_t s = static_cast<uint32_t>(start) * kHeadings + k;
    if (!pose_ok_[s]) continue;
    cost[s] = 0;
    open.push({heuristic(start), s});
  }
  while (!open.empty()) {
    const auto [f, s] = open.top();
    open.pop();
    const int n = static_cast<int>(s / kHeadings), k = static_cast<int>(s % kHeadings);
    if (f > cost[s] + heuristic(n) + 1e-9) continue;  // a stale entry
    if (n == goal) return length[s] + links;
    const auto relax = [&](uint32_t t, double c, double len) {
      if (c < cost[t]) {
        cost[t] = c;
        length[t] = len;
        open.push({c + heuristic(static_cast<int>(t / kHeadings)), t});
      }
    };
    if (move_ok_[s]) {
      const Move& m = moves_[k];
      const uint32_t t = static_cast<uint32_t>(n + m.dj * nx_ + m.di) * kHeadings + k;
      relax(t, cost[s] + m.length, length[s] + m.length);
    }
    for (int turn : {1, kHeadings - 1}) {
      const uint32_t t = static_cast<uint32_t>(n) * kHeadings + (k + turn) % kHeadings;
      if (pose_ok_[t]) relax(t, cost[s] + options_.turn_cost, length[s]);
    }
  }
  return std::nullopt;
}

}  // namespace muons::sim
