// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/pipeline/calibration_check.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/core/scan_grid.h"
#include "regcal/core/statistics.h"
#include "regcal/region/cloud_segments.h"
#include "regcal/region/common_visibility.h"
#include "regcal/region/lidar_region.h"
#include "regcal/region/region_overlap.h"
#include "regcal/solver/edge_alignment.h"

namespace regcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool InImage(const Camera& camera, const Eigen::Vector2d& uv) {
  return uv.x() >= 0 && uv.y() >= 0 && uv.x() <= camera.width - 1 && uv.y() <= camera.height - 1;
}

// C p = R(omega) (p - d) applied to a point in the checked camera's frame.
struct Correction {
  Eigen::Matrix3d r;
  Eigen::Vector3d d;
  explicit Correction(const CorrectionVector& c)
      : r(RotationFromVector(Eigen::Vector3d(DegToRad(c[0]), DegToRad(c[1]), DegToRad(c[2])))),
        d(c.tail<3>()) {}
  Eigen::Vector3d operator()(const Eigen::Vector3d& p) const { return r * (p - d); }
};

// The edge points of a frame in the checked camera's frame, with their tile.
struct EdgeSet {
  std::vector<Eigen::Vector3d> q;
  std::vector<int> group;
};

// D at a sub-pixel position (pixel centres at integers); `outside` off the
// image.
double Bilinear(const cv::Mat1f& d, const Eigen::Vector2d& uv, int w, int h, double outside) {
  const double x = uv.x(), y = uv.y();
  if (!(x >= 0 && y >= 0 && x <= w - 1 && y <= h - 1)) return outside;
  const int x0 = std::min(w - 2, static_cast<int>(x)), y0 = std::min(h - 2, static_cast<int>(y));
  const double fx = x - x0, fy = y - y0;
  return (1 - fy) * ((1 - fx) * d(y0, x0) + fx * d(y0, x0 + 1)) +
         fy * ((1 - fx) * d(y0 + 1, x0) + fx * d(y0 + 1, x0 + 1));
}

// E (see the header) of the points whose group is not `left_out`.
double EdgeCost(const Camera& camera, const cv::Mat1f& distance, const EdgeSet& edges,
                const CorrectionVector& c, double tau, int left_out = -1) {
  const Correction correction(c);
  double sum = 0.0;
  int n = 0;
  const int w = distance.cols, h = distance.rows;
  for (size_t i = 0; i < edges.q.size(); ++i) {
    if (edges.group[i] == left_out) continue;
    ++n;
    Eigen::Vector2d uv;
    if (!camera.Project(correction(edges.q[i]), &uv)) {
      sum += tau;
      continue;
    }
    sum += std::min(Bilinear(distance, uv, w, h, tau), tau);
  }
  return n == 0 ? 0.0 : sum / n;
}

// Compass search of E over the six parameters from `start`; steps from
// first_step_deg (metres_per_degree of it along the axes) halving to the
// final step, tau = max(tau_px, 1.5 step ppd) at each level.
CorrectionVector SearchCorrection(const Camera& camera, const cv::Mat1f& distance,
                                  const EdgeSet& edges, const CorrectionVector& start,
                                  double first_step_deg, bool follow_tau, int left_out,
                                  const CheckOptions& options, double ppd, double base_tau,
                                  int* evaluations, int parameters = 6) {
  CorrectionVector x = start;
  int budget = options.max_evaluations;
  for (double step = first_step_deg; step >= options.final_step_deg * 0.999 && budget > 0;
       step *= 0.5) {
    const double tau = follow_tau ? std::max(base_tau, 1.5 * step * ppd) : base_tau;
    double best = EdgeCost(camera, distance, edges, x, tau, left_out);
    --budget;
    for (bool moved = true; moved && budget > 0;) {
      moved = false;
      for (int k = 0; k < parameters && budget > 0; ++k) {
        const double h = k < 3 ? step : step * options.metres_per_degree;
        for (int sign : {-1, 1}) {
          CorrectionVector candidate = x;
          candidate[k] += sign * h;
          const double limit = k < 3 ? options.max_rotation_deg : options.max_translation_m;
          if (std::abs(candidate[k]) > limit) continue;
          const double cost = EdgeCost(camera, distance, edges, candidate, tau, left_out);
          --budget;
          if (cost < best - 1e-9) {
            best = cost;
            x = candidate;
            moved = true;
            break;
          }
        }
      }
    }
  }
  *evaluations += options.max_evaluations - budget;
  return x;
}

// Canny edges of the image (0/255) and D, the distance to the nearest.
void ImageEdges(const cv::Mat3b& image, const CheckOptions& options, cv::Mat1b* edges,
                cv::Mat1f* distance) {
  cv::Mat1b grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  if (options.edge_blur_px > 0)
    cv::GaussianBlur(grey, grey, cv::Size(), options.edge_blur_px, options.edge_blur_px);
  cv::Canny(grey, *edges, options.canny_low, options.canny_high, 3, true);
  cv::Mat1b not_edge = *edges == 0;
  cv::distanceTransform(not_edge, *distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
}

// Depth edges (region/scan_edges.h) and intensity edges along the rings of
// the sweep (lidar frame).
std::vector<Eigen::Vector3d> SweepEdgePoints(const PointCloud& cloud, const ScanGrid& grid,
                                             const CheckOptions& options) {
  std::vector<Eigen::Vector3d> out;
  if (!grid.valid()) return out;
  for (const DepthEdgePoint& e : FindDepthEdges(cloud.xyz, grid, options.depth_edges))
    out.push_back(e.position);
  if (cloud.intensity.size() != cloud.size()) return out;
  std::vector<double> values(cloud.intensity.begin(), cloud.intensity.end());
  std::sort(values.begin(), values.end());
  const double p95 = values.empty() ? 0.0 : values[static_cast<size_t>(0.95 * (values.size() - 1))];
  if (!(p95 > 0)) return out;
  const double jump = options.intensity_jump * p95;
  for (int i = 0; i < grid.num_points(); ++i) {
    if (grid.Ring(i) < 0) continue;
    const int j = grid.AlongRing(i, 1, 1);
    if (j < 0) continue;
    const Eigen::Vector3d& a = cloud.xyz[i];
    const Eigen::Vector3d& b = cloud.xyz[j];
    const double ra = a.norm(), rb = b.norm();
    if (ra < options.depth_edges.min_range_m || rb < options.depth_edges.min_range_m) continue;
    if (std::abs(ra - rb) > options.depth_edges.min_jump_m) continue;
    const double ia = cloud.intensity[i], ib = cloud.intensity[j];
    const double lo = std::min(ia, ib), hi = std::max(ia, ib);
    if (hi - lo > jump && hi > options.intensity_ratio * std::max(lo, 1e-6 * p95))
      out.push_back(0.5 * (a + b));
  }
  return out;
}

// Region pairs fixed at the checked pose: the lidar side and the mask
// (with the masks joined to it) on the pairing's grid.
struct RegionCheck {
  std::vector<LidarRegion> segments;
  PairingMasks masks;
  std::vector<RegionMatch> pairs;
  std::vector<cv::Mat1b> pair_masks;  // on the grid
};

double RegionDelta(const Camera& camera, const Rigid3d& pose, const RegionCheck& regions,
                   int grid_scale) {
  double sum = 0.0, weight = 0.0;
  for (size_t k = 0; k < regions.pairs.size(); ++k) {
    const cv::Mat1b footprint =
        ProjectedFootprint(camera, pose, regions.segments[regions.pairs[k].segment], grid_scale);
    const double w = cv::countNonZero(regions.pair_masks[k]);
    sum += w * DeltaPercent(regions.pair_masks[k], footprint);
    weight += w;
  }
  return weight > 0 ? sum / weight : kNaN;
}

// A depth jump along a ring: the near side's point and the far side's,
// both seen by the camera at the checked pose (camera frame).
struct DepthJump {
  Eigen::Vector3d near, far;
};

// Whether an image edge lies on the segment between the two projections.
bool EdgeBetween(const cv::Mat1b& edges, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const int n = std::max(2, static_cast<int>(std::ceil((b - a).norm())) + 1);
  for (int s = 0; s <= n; ++s) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(s) / n);
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    if (x < 0 || y < 0 || x >= edges.cols || y >= edges.rows) continue;
    if (edges(y, x)) return true;
  }
  return false;
}

double OcclusionConsistency(const Camera& camera, const cv::Mat1b& edges,
                            const std::vector<DepthJump>& jumps, const CorrectionVector& c) {
  const Correction correction(c);
  int n = 0, consistent = 0;
  for (const DepthJump& j : jumps) {
    Eigen::Vector2d a, b;
    if (!camera.Project(correction(j.near), &a) || !camera.Project(correction(j.far), &b)) continue;
    if (!InImage(camera, a) || !InImage(camera, b)) continue;
    ++n;
    consistent += EdgeBetween(edges, a, b);
  }
  return n == 0 ? kNaN : static_cast<double>(consistent) / n;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::string AxisList(const std::vector<int>& axes) {
  std::string s;
  for (size_t i = 0; i < axes.size(); ++i)
    s += (i ? (i + 1 == axes.size() ? " and " : ", ") : "") +
         std::string(CorrectionAxisName(axes[i]));
  return s;
}

// The verdict rule of docs/design.md, "Check".
CheckJudgement Judge(const CorrectionVector& c, const CorrectionVector& sigma,
                     const std::array<bool, 6>& judged, const Rigid3d& pose,
                     const CheckOptions& options, const std::string& not_checkable_reason) {
  CheckJudgement j;
  j.correction = c;
  j.sigma = sigma;
  j.judged = judged;
  j.cam_from_lidar = CorrectionTransform(c) * pose;
  j.rotation_deg = c.head<3>().norm();
  j.translation_m = c.tail<3>().norm();
  if (!not_checkable_reason.empty()) {
    j.verdict = CheckVerdict::kNotCheckable;
    j.correction.setZero();
    j.cam_from_lidar = pose;
    j.rotation_deg = j.translation_m = 0.0;
    j.message = "not checkable: " + not_checkable_reason;
    return j;
  }
  std::vector<int> off_rot, off_tra, unjudged;
  for (int k = 0; k < 6; ++k) {
    if (!judged[k]) {
      unjudged.push_back(k);
      continue;
    }
    const double tol = k < 3 ? options.tolerance_deg : options.tolerance_m;
    if (std::abs(c[k]) > std::max(options.z * sigma[k], tol))
      (k < 3 ? off_rot : off_tra).push_back(k);
  }
  if (!off_rot.empty() || !off_tra.empty()) {
    j.verdict = CheckVerdict::kOff;
    std::string what;
    if (!off_rot.empty())
      what += "about " + Fixed(j.rotation_deg, 2) + " deg (" + AxisList(off_rot) + ")";
    if (!off_tra.empty())
      what += std::string(what.empty() ? "" : " and ") + "about " +
              Fixed(100 * j.translation_m, 1) + " cm (" + AxisList(off_tra) + ")";
    j.message = "off by " + what +
                "; recalibrate, or run `regcal calibrate` with --initial at this pose (or at the "
                "preferred correction)";
  } else if (unjudged.size() == 6) {
    j.verdict = CheckVerdict::kNotCheckable;
    j.message = "not checkable: no direction is constrained well enough by the edges";
  } else {
    j.verdict = CheckVerdict::kConsistent;
    j.message = "consistent: the preferred correction (" + Fixed(j.rotation_deg, 2) + " deg, " +
                Fixed(100 * j.translation_m, 1) + " cm) is within its uncertainty";
  }
  if (!unjudged.empty() && unjudged.size() < 6)
    j.message += "; cannot judge " + AxisList(unjudged) +
                 " (too few edges or regions constrain these directions)";
  return j;
}

}  // namespace

Rigid3d CorrectionTransform(const CorrectionVector& c) {
  const Correction k(c);
  return Rigid3d(k.r, -k.r * k.d);
}

const char* CorrectionAxisName(int k) {
  static const char* const kNames[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  return k >= 0 && k < 6 ? kNames[k] : "?";
}

const char* CheckVerdictName(CheckVerdict verdict) {
  switch (verdict) {
    case CheckVerdict::kConsistent:
      return "consistent";
    case CheckVerdict::kOff:
      return "off";
    case CheckVerdict::kNotCheckable:
      return "not checkable";
  }
  return "not checkable";
}

FrameCheck CheckFrameCalibration(const Camera& camera, const CheckFrame& frame,
                                 const Rigid3d& cam_from_lidar, const CheckOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  FrameCheck out;
  out.name = frame.name;
  if (frame.image.empty())
    throw Error("frame '" + frame.name + "': no image; give the camera's image of this sweep");
  if (frame.image.cols != camera.width || frame.image.rows != camera.height)
    throw Error("frame '" + frame.name + "': the image is " + std::to_string(frame.image.cols) +
                "x" + std::to_string(frame.image.rows) + " pixels but the camera is " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                "; give this camera's images (not resized or cropped), or its camera file");
  for (size_t m = 0; m < frame.masks.size(); ++m)
    if (frame.masks[m].cols != camera.width || frame.masks[m].rows != camera.height)
      throw Error("frame '" + frame.name + "': mask '" +
                  (m < frame.mask_names.size() ? frame.mask_names[m] : std::to_string(m)) +
                  "' is not of the camera's size (" + std::to_string(camera.width) + "x" +
                  std::to_string(camera.height) + "); give masks made from this image");
  const double ppd = EdgePixelsPerDegree(camera);
  const double tau = std::clamp(options.tau_deg * ppd, options.min_tau_px, options.tau_px);

  // Image edges and the sweep's edges seen at the pose.
  cv::Mat1b image_edges;
  cv::Mat1f distance;
  ImageEdges(frame.image, options, &image_edges, &distance);
  const ScanGrid grid = ScanGridOfCloud(frame.cloud);
  const std::vector<Eigen::Vector3d> sweep_edges = SweepEdgePoints(frame.cloud, grid, options);
  std::vector<Eigen::Vector3d> seen;
  std::vector<Eigen::Vector2d> seen_uv;
  for (const Eigen::Vector3d& p : sweep_edges) {
    const Eigen::Vector3d q = cam_from_lidar * p;
    Eigen::Vector2d uv;
    if (camera.Project(q, &uv) && InImage(camera, uv)) {
      seen.push_back(q);
      seen_uv.push_back(uv);
    }
  }
  EdgeSet edges;
  const size_t stride =
      std::max<size_t>(1, (seen.size() + options.max_points - 1) / std::max(1, options.max_points));
  const int tiles = std::max(1, options.tiles);
  const int groups = std::max(2, options.jackknife_groups);
  for (size_t i = 0; i < seen.size(); i += stride) {
    edges.q.push_back(seen[i]);
    const int tx = std::min(tiles - 1, static_cast<int>(seen_uv[i].x() * tiles / camera.width));
    const int ty = std::min(tiles - 1, static_cast<int>(seen_uv[i].y() * tiles / camera.height));
    // Neighbouring tiles fall in different groups.
    edges.group.push_back((tx * 3 + ty * 5) % groups);
  }
  const long long edge_pixels = cv::countNonZero(image_edges);
  out.at_pose.edge_points = static_cast<int>(seen.size());
  out.at_pose.edge_cost_px = EdgeCost(camera, distance, edges, CorrectionVector::Zero(), tau);

  // Occlusion consistency: depth jumps along the rings whose sides the
  // camera sees at the pose.
  std::vector<DepthJump> jumps;
  if (grid.valid()) {
    const FusedCloud fused = FuseCloud(camera, cam_from_lidar, frame.cloud.xyz, frame.cloud.ring,
                                       cv::Mat3b(), options.fuse);
    for (int i = 0; i < grid.num_points(); ++i) {
      if (grid.Ring(i) < 0 || !fused.visible[i]) continue;
      for (int dir : {-1, 1}) {
        const int j = grid.AlongRing(i, dir, 1);
        if (j < 0 || !fused.visible[j]) continue;
        const double ri = frame.cloud.xyz[i].norm(), rj = frame.cloud.xyz[j].norm();
        if (ri < options.depth_edges.min_range_m) continue;
        if (rj - ri >
            std::max(options.depth_edges.min_jump_m, options.depth_edges.jump_fraction * ri))
          jumps.push_back(
              {cam_from_lidar * frame.cloud.xyz[i], cam_from_lidar * frame.cloud.xyz[j]});
      }
    }
  }
  auto occlusion = [&](const CorrectionVector& c) {
    return OcclusionConsistency(camera, image_edges, jumps, c);
  };
  out.at_pose.occlusion_jumps = static_cast<int>(jumps.size());
  out.at_pose.occlusion_consistency = jumps.empty() ? -1.0 : occlusion(CorrectionVector::Zero());

  // Region agreement: planar segments paired with the masks at the pose.
  RegionCheck regions;
  const int grid_scale = std::max(1, options.pairing.grid_scale);
  if (!frame.masks.empty()) {
    const std::vector<CloudSegment> planes = SegmentPlanes(frame.cloud);
    const MeshingOptions meshing = WithSensorElevationLimits(
        MeshingOptions(), EstimateScanPattern(frame.cloud.xyz, frame.cloud.ring));
    for (size_t k = 0; k < planes.size(); ++k) {
      if (planes[k].kind != SegmentKind::kPlane) continue;
      std::vector<Eigen::Vector3d> points;
      std::vector<int> rings;
      for (int i : planes[k].indices) {
        points.push_back(frame.cloud.xyz[i]);
        if (frame.cloud.ring.size() == frame.cloud.size()) rings.push_back(frame.cloud.ring[i]);
      }
      try {
        regions.segments.push_back(
            MeshFromPoints("plane " + std::to_string(k), points, rings, meshing));
      } catch (const Error&) {
      }
    }
    PairingOptions pairing = options.pairing;
    pairing.search_radius_px = std::max(pairing.search_radius_px, options.pairing_search_deg * ppd);
    regions.masks = PreparePairingMasks(camera, frame.mask_names, frame.masks, pairing);
    const PixelRays rays(camera);
    const PairingResult paired = PairSegmentsWithMasks(camera, rays, cam_from_lidar,
                                                       regions.segments, regions.masks, pairing);
    for (const RegionMatch& m : paired.pairs) {
      cv::Mat1b mask = regions.masks.OnGrid(m.mask);
      for (int e : m.extra_masks) mask |= regions.masks.OnGrid(e);
      regions.pairs.push_back(m);
      regions.pair_masks.push_back(mask);
    }
  }
  auto region_delta = [&](const CorrectionVector& c) {
    return regions.pairs.empty()
               ? kNaN
               : RegionDelta(camera, CorrectionTransform(c) * cam_from_lidar, regions, grid_scale);
  };
  out.at_pose.region_pairs = static_cast<int>(regions.pairs.size());
  out.at_pose.region_delta_percent =
      regions.pairs.empty() ? -1.0 : region_delta(CorrectionVector::Zero());

  // Sensitivity grid about the pose.
  for (int k = 0; k < 6; ++k) {
    SensitivityCurve& curve = out.sensitivity[k];
    const double unit = k < 3 ? options.grid_rotation_deg : options.grid_translation_m;
    std::vector<double> offsets = {0.0};
    for (double f : options.grid_fractions) {
      offsets.push_back(f * unit);
      offsets.push_back(-f * unit);
    }
    std::sort(offsets.begin(), offsets.end());
    for (double o : offsets) {
      CorrectionVector c = CorrectionVector::Zero();
      c[k] = o;
      curve.offset.push_back(o);
      curve.edge_cost_px.push_back(edges.q.empty() ? kNaN
                                                   : EdgeCost(camera, distance, edges, c, tau));
      curve.occlusion_consistency.push_back(occlusion(c));
      curve.region_delta_percent.push_back(region_delta(c));
    }
  }

  // Not checkable at all: too few edges in the sweep or in the image.
  std::string reason;
  if (static_cast<int>(seen.size()) < options.min_edge_points)
    reason = "too few lidar edges in the image (" + std::to_string(seen.size()) + ", need " +
             std::to_string(options.min_edge_points) +
             "); the sweep's depth and intensity edges must be seen by the camera";
  else if (edge_pixels < 20LL * options.min_edge_points)
    reason = "the image has too few edges (" + std::to_string(edge_pixels) +
             " edge pixels): a blank, over- or under-exposed image cannot be checked";
  CorrectionVector c = CorrectionVector::Zero(), sigma = CorrectionVector::Zero();
  std::array<bool, 6> judged{};
  if (reason.empty()) {
    // A coarse search (the basin of a pose some degrees off) and a fine one
    // (a pose near right, which the coarse levels' wide tau may lead astray);
    // the answer is the one of lower E at the final tau.
    // The rotation alone first, from steps of search_step_deg (a pose some
    // degrees off: near and far edges move alike), then all six from an
    // eighth of that; and all six from the pose with the small steps alone
    // (a pose near right, which the coarse levels' wide tau may lead
    // astray). The answer is the one of lower E at the final tau.
    CorrectionVector coarse =
        SearchCorrection(camera, distance, edges, CorrectionVector::Zero(), options.search_step_deg,
                         true, -1, options, ppd, tau, &out.evaluations, 3);
    coarse = SearchCorrection(camera, distance, edges, coarse, 0.125 * options.search_step_deg,
                              true, -1, options, ppd, tau, &out.evaluations);
    const CorrectionVector fine = SearchCorrection(
        camera, distance, edges, CorrectionVector::Zero(), 0.125 * options.search_step_deg, true,
        -1, options, ppd, tau, &out.evaluations);
    c = EdgeCost(camera, distance, edges, coarse, tau) <
                EdgeCost(camera, distance, edges, fine, tau)
            ? coarse
            : fine;
    // Delete-one-group jackknife about the answer.
    std::vector<CorrectionVector> answers;
    for (int g = 0; g < groups; ++g) {
      if (std::find(edges.group.begin(), edges.group.end(), g) == edges.group.end()) continue;
      answers.push_back(SearchCorrection(camera, distance, edges, c, 16 * options.final_step_deg,
                                         false, g, options, ppd, tau, &out.evaluations));
    }
    CorrectionVector mean = CorrectionVector::Zero();
    for (const auto& a : answers) mean += a;
    if (!answers.empty()) mean /= static_cast<double>(answers.size());
    const double n = static_cast<double>(answers.size());
    for (const auto& a : answers) sigma += (a - mean).cwiseAbs2();
    if (n > 1) sigma = (sigma * (n - 1) / n).cwiseSqrt();
    // A direction that leaves E flat has no jackknife scatter either: its
    // sigma from the rise of E at +-h, a parabola's offset at which E rises
    // by its own noise, sigma_E = s / sqrt(N / 20) (s the scatter of the
    // truncated distances, edge points about 20 to an independent piece).
    double s2 = 0.0, mean_r = 0.0;
    std::vector<double> r;
    {
      const Correction corr(c);
      for (const auto& q : edges.q) {
        Eigen::Vector2d uv;
        double v = tau;
        if (camera.Project(corr(q), &uv) && InImage(camera, uv))
          v = std::min<double>(distance(static_cast<int>(std::lround(uv.y())),
                                        static_cast<int>(std::lround(uv.x()))),
                               tau);
        r.push_back(v);
        mean_r += v;
      }
      mean_r /= std::max<size_t>(1, r.size());
      for (double v : r) s2 += (v - mean_r) * (v - mean_r);
      s2 /= std::max<size_t>(1, r.size());
    }
    const double sigma_e = std::sqrt(s2) / std::sqrt(std::max(1.0, r.size() / 20.0));
    const double e0 = EdgeCost(camera, distance, edges, c, tau);
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 0.25 * options.grid_rotation_deg : 0.25 * options.grid_translation_m;
      CorrectionVector cp = c, cm = c;
      cp[k] += h;
      cm[k] -= h;
      const double rise = 0.5 * (EdgeCost(camera, distance, edges, cp, tau) +
                                 EdgeCost(camera, distance, edges, cm, tau)) -
                          e0;
      out.evaluations += 2;
      const double curvature_sigma =
          rise > 1e-9 ? h * std::sqrt(sigma_e / rise) : std::numeric_limits<double>::infinity();
      sigma[k] = std::max(
          {sigma[k], curvature_sigma, k < 3 ? options.min_sigma_deg : options.min_sigma_m});
      judged[k] = sigma[k] <= (k < 3 ? options.max_sigma_deg : options.max_sigma_m);
    }
  }
  out.judgement = Judge(c, sigma, judged, cam_from_lidar, options, reason);
  out.at_correction = out.at_pose;
  if (reason.empty()) {
    out.at_correction.edge_cost_px = EdgeCost(camera, distance, edges, c, tau);
    out.at_correction.occlusion_consistency = jumps.empty() ? -1.0 : occlusion(c);
    out.at_correction.region_delta_percent = regions.pairs.empty() ? -1.0 : region_delta(c);
  }
  out.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<DriftStep> FindDriftSteps(const std::vector<FrameCheck>& frames,
                                      const CheckOptions& options) {
  // Binary segmentation: in [lo, hi) the split whose means before and after
  // differ most in units of their standard error,
  //   z_k = |mean_a - mean_b| / sqrt(s_a^2 / n_a + s_b^2 / n_b),
  // s the frames' sigma (root mean square) or their scatter, the larger.
  std::vector<int> usable;
  for (size_t f = 0; f < frames.size(); ++f)
    if (frames[f].judgement.verdict != CheckVerdict::kNotCheckable ||
        std::any_of(frames[f].judgement.judged.begin(), frames[f].judgement.judged.end(),
                    [](bool b) { return b; }))
      usable.push_back(static_cast<int>(f));
  std::vector<DriftStep> steps;
  std::vector<std::pair<int, int>> todo = {{0, static_cast<int>(usable.size())}};
  while (!todo.empty()) {
    const auto [lo, hi] = todo.back();
    todo.pop_back();
    if (hi - lo < 4) continue;
    DriftStep best;
    int best_split = -1;
    for (int split = lo + 2; split <= hi - 2; ++split) {
      DriftStep step;
      for (int k = 0; k < 6; ++k) {
        // Robust to a frame whose search went astray: the median and
        // 1.4826 times the median absolute deviation, the median's standard
        // error taken as 1.25 sigma / sqrt(n).
        auto stats = [&](int a, int b, double* centre, double* se) {
          std::vector<double> values, deviations;
          double s2 = 0;
          for (int i = a; i < b; ++i) {
            const auto& j = frames[usable[i]].judgement;
            values.push_back(j.correction[k]);
            s2 += j.sigma[k] * j.sigma[k];
          }
          const double m = Median(values);
          for (double v : values) deviations.push_back(std::abs(v - m));
          const double spread = 1.4826 * Median(deviations);
          const int n = b - a;
          *centre = m;
          *se = 1.5625 * std::max(s2 / n, spread * spread) / n;
        };
        double ma, sa, mb, sb;
        stats(lo, split, &ma, &sa);
        stats(split, hi, &mb, &sb);
        step.change[k] = mb - ma;
        const double tol = k < 3 ? options.tolerance_deg : options.tolerance_m;
        const double z = std::abs(mb - ma) / std::sqrt(std::max(1e-18, sa + sb));
        if (std::abs(mb - ma) > tol) step.z = std::max(step.z, z);
      }
      if (step.z > best.z) {
        best = step;
        best_split = split;
      }
    }
    if (best_split < 0 || best.z < options.drift_z) continue;
    best.before = usable[best_split - 1];
    steps.push_back(best);
    todo.push_back({lo, best_split});
    todo.push_back({best_split, hi});
  }
  std::sort(steps.begin(), steps.end(),
            [](const DriftStep& a, const DriftStep& b) { return a.before < b.before; });
  return steps;
}

SetCheck CheckCalibration(const Camera& camera, const std::vector<CheckFrame>& frames,
                          const Rigid3d& cam_from_lidar, const CheckOptions& options) {
  if (frames.empty()) throw Error("no frame to check; give --cloud and --image (per frame)");
  SetCheck out;
  for (const CheckFrame& frame : frames)
    out.frames.push_back(CheckFrameCalibration(camera, frame, cam_from_lidar, options));
  out.steps = FindDriftSteps(out.frames, options);
  // The set: the frames after the last step, each axis the inverse-variance
  // mean of the frames that judge it, sigma the larger of the mean's and the
  // frames' scatter over sqrt(n).
  const int first = out.steps.empty() ? 0 : out.steps.back().before + 1;
  CorrectionVector c = CorrectionVector::Zero(), sigma = CorrectionVector::Zero();
  std::array<bool, 6> judged{};
  for (int k = 0; k < 6; ++k) {
    double sw = 0, swc = 0;
    std::vector<double> values;
    for (size_t f = first; f < out.frames.size(); ++f) {
      const CheckJudgement& j = out.frames[f].judgement;
      if (!j.judged[k]) continue;
      const double w = 1.0 / (j.sigma[k] * j.sigma[k]);
      sw += w;
      swc += w * j.correction[k];
      values.push_back(j.correction[k]);
    }
    if (values.empty()) continue;
    c[k] = swc / sw;
    double v = 0;
    for (double x : values) v += (x - c[k]) * (x - c[k]);
    const double n = static_cast<double>(values.size());
    sigma[k] = std::max(std::sqrt(1.0 / sw), n > 1 ? std::sqrt(v / (n - 1) / n) : 0.0);
    judged[k] = true;
  }
  const bool any = std::any_of(judged.begin(), judged.end(), [](bool b) { return b; });
  std::string none;
  if (!any) {
    none = "no frame could be checked";
    for (const FrameCheck& f : out.frames)
      if (f.judgement.verdict == CheckVerdict::kNotCheckable) {
        none += " (" + f.name + ": " + f.judgement.message + ")";
        break;
      }
  }
  out.judgement = Judge(c, sigma, judged, cam_from_lidar, options, none);
  if (!out.steps.empty()) {
    out.judgement.verdict = CheckVerdict::kOff;
    std::string where;
    for (const DriftStep& s : out.steps)
      where += (where.empty() ? "" : ", ") + std::to_string(s.before + 1) + " and " +
               std::to_string(s.before + 2);
    out.judgement.message = "the preferred correction steps between frames " + where +
                            " (a mount that moved); after the last step: " + out.judgement.message;
  }
  return out;
}

namespace {

nlohmann::ordered_json MatrixJson(const Eigen::Matrix4d& m) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

nlohmann::ordered_json Number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json JudgementJson(const CheckJudgement& j) {
  nlohmann::ordered_json c;
  c["cam_from_lidar"] = MatrixJson(j.cam_from_lidar.ToMatrix4());
  c["rotation_deg"] = j.rotation_deg;
  c["translation_m"] = j.translation_m;
  nlohmann::ordered_json axes, sig, judged;
  for (int k = 0; k < 6; ++k) {
    axes[CorrectionAxisName(k)] = j.correction[k];
    sig[CorrectionAxisName(k)] = Number(j.sigma[k]);
    judged[CorrectionAxisName(k)] = j.judged[k];
  }
  c["axes"] = axes;
  c["sigma"] = sig;
  c["judged"] = judged;
  return c;
}

nlohmann::ordered_json SignalsJson(const CheckSignals& s) {
  nlohmann::ordered_json j;
  j["edge_cost_px"] = s.edge_cost_px;
  j["edge_points"] = s.edge_points;
  j["region_delta_percent"] = s.region_delta_percent >= 0 ? Number(s.region_delta_percent)
                                                          : nlohmann::ordered_json(nullptr);
  j["region_pairs"] = s.region_pairs;
  j["occlusion_consistency"] = s.occlusion_consistency >= 0 ? Number(s.occlusion_consistency)
                                                            : nlohmann::ordered_json(nullptr);
  j["occlusion_jumps"] = s.occlusion_jumps;
  return j;
}

nlohmann::ordered_json Series(const std::vector<double>& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (double x : v) a.push_back(Number(x));
  return a;
}

}  // namespace

std::string CheckToJson(const SetCheck& check, const Rigid3d& cam_from_lidar) {
  nlohmann::ordered_json doc;
  doc["verdict"] = CheckVerdictName(check.judgement.verdict);
  doc["message"] = check.judgement.message;
  doc["correction"] = JudgementJson(check.judgement);
  doc["checked_cam_from_lidar"] = MatrixJson(cam_from_lidar.ToMatrix4());
  doc["units"] =
      "rx ry rz: degrees about the camera's x (right), y (down), z (optical axis); "
      "tx ty tz: metres of the camera centre's move along them";
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  for (const FrameCheck& f : check.frames) {
    nlohmann::ordered_json j;
    j["name"] = f.name;
    j["verdict"] = CheckVerdictName(f.judgement.verdict);
    j["message"] = f.judgement.message;
    j["correction"] = JudgementJson(f.judgement);
    j["signals"] = SignalsJson(f.at_pose);
    j["signals_at_correction"] = SignalsJson(f.at_correction);
    nlohmann::ordered_json sens;
    for (int k = 0; k < 6; ++k) {
      nlohmann::ordered_json s;
      s["offset"] = Series(f.sensitivity[k].offset);
      s["edge_cost_px"] = Series(f.sensitivity[k].edge_cost_px);
      s["region_delta_percent"] = Series(f.sensitivity[k].region_delta_percent);
      s["occlusion_consistency"] = Series(f.sensitivity[k].occlusion_consistency);
      sens[CorrectionAxisName(k)] = s;
    }
    j["sensitivity"] = sens;
    j["time_ms"] = f.time_ms;
    frames.push_back(j);
  }
  doc["frames"] = frames;
  nlohmann::ordered_json steps = nlohmann::ordered_json::array();
  for (const DriftStep& s : check.steps) {
    nlohmann::ordered_json j;
    j["after_frame"] = s.before + 1;  // 1-based: between this frame and the next
    j["z"] = s.z;
    nlohmann::ordered_json change;
    for (int k = 0; k < 6; ++k) change[CorrectionAxisName(k)] = s.change[k];
    j["change"] = change;
    steps.push_back(j);
  }
  doc["steps"] = steps;
  return doc.dump(2) + "\n";
}

}  // namespace regcal
