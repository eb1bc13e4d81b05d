// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Synthetic driving scenes (`regcal synth --world driving`): a random street
// (road with paint and kerbs, pavements, facades with windows and doors,
// parked and moving cars, poles, signs, traffic lights, a gantry, trees and
// bushes) built from primitives that are ray cast exactly, seen by a spinning
// lidar model and a camera at a known cam_from_lidar, with masks like Segment
// Anything's automatic ones (whole objects, parts, unions, noisy outlines,
// junk) and the ground truth of every mask and every lidar point.
//
// Frames: the lidar frame is x forward, y left, z up, the sensor at the
// origin 1.7..2.0 m above the road. Scenes are built in a street frame (x
// along the road, y left, z up, road surface z = 0) and mapped into the lidar
// frame by the vehicle's pose on the road (heading, pitch, roll, lane).
//
// Point order of the sweeps:
//   - pandar64 and vlp16 (cloud.pcd, x y z intensity ring): firing order,
//     column after column in the direction of rotation (clockwise seen from
//     above: atan2(y, x) decreasing, starting behind the sensor at +180 deg),
//     within a column the lasers in ring order;
//   - hdl64 (cloud.bin / velodyne/000000.bin, KITTI float32 x y z
//     reflectance, no ring field): KITTI's order, scan line by scan line (one
//     laser per line), the highest laser first; each line is one full
//     rotation sorted by atan2(y, x) decreasing from +180 deg to -180 deg
//     (starting behind the sensor, clockwise seen from above), so that a new
//     line starts where the azimuth increases (wraps from about -180 to about
//     +180 deg). Missing returns are absent.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "regcal/camera/camera.h"
#include "regcal/core/rigid3.h"
#include "regcal/io/cloud_io.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {

enum class DrivingSensor { kPandar64, kHdl64, kVlp16 };
enum class DrivingSceneFormat { kRegcal, kKitti, kKittiRaw };

// "pandar64" | "hdl64" | "vlp16"; "regcal" | "kitti" | "kitti-raw". Throw regcal::Error
// naming the accepted values.
DrivingSensor ParseDrivingSensor(const std::string& name);
DrivingSceneFormat ParseDrivingSceneFormat(const std::string& name);
std::string DrivingSensorName(DrivingSensor sensor);

// The sensor models (elevation table, per-laser azimuth offsets, azimuth
// step; range noise 0.02 m, max range 120 m):
//   - pandar64: Hesai Pandar64's nominal table, +14.882 .. -24.897 deg,
//     uneven: 0.167 deg apart from +1.86 to -6.06 deg, 1..4 deg above, 1 deg
//     then 5..6 deg at the bottom; ring 0 the top laser (Hesai's channel
//     order); azimuth offsets -5.208 .. +5.208 deg; 0.2 deg azimuth step;
//   - hdl64: Velodyne HDL-64E-like (KITTI): upper block of 32 lasers +2 ..
//     -8.33 deg 1/3 deg apart, lower block of 32 lasers -8.83 .. -24.33 deg
//     1/2 deg apart, each laser's elevation off by up to +-0.03 deg and its
//     azimuth by up to +-3 deg (a fixed table, the same every scene); ring 0
//     the top laser; 0.17 deg azimuth step;
//   - vlp16: 16 lasers -15 .. +15 deg, 2 deg apart, ring 0 the lowest
//     (Velodyne's driver), no azimuth offsets, 0.2 deg azimuth step.
SpinningLidarOptions DrivingLidarOptions(DrivingSensor sensor);

enum class DrivingObjectKind {
  kRoad,      // the carriageway: surface, paint marks, kerbs
  kPavement,  // pavement and ground beyond the kerbs
  kFacade,    // a building front
  kCar,
  kPole,  // a bare pole or a sign on its pole
  kTrafficLight,
  kGantry,
  kTree,
  kBush,
  kEgo,  // the ego vehicle: seen by the camera, never returned by the lidar
};

enum class DrivingPartKind {
  kRoadSurface,
  kPaint,
  kKerb,
  kPavement,
  kWall,
  kWindow,  // a facade's window
  kDoor,
  kCarBody,
  kCarWindow,  // glass: the lidar passes through or returns nothing
  kWheel,
  kPole,
  kSignPlate,
  kLightHousing,
  kLamp,
  kBeam,
  kTrunk,
  kCrown,  // sparse for the lidar: each ray returns with a probability
  kBush,
  kEgoBody,
};

// What the lidar measures on a part.
enum class LidarResponse {
  kSolid,        // a return on the surface
  kPassThrough,  // glass: the ray goes on through the whole primitive
  kAbsorb,       // no return, and nothing behind (dark glass, the ego vehicle)
  kSparse,       // a return inside the volume with return_probability, else pass through
};

struct DrivingObject {
  int id = 0;  // >= 1; objects[id - 1]
  DrivingObjectKind kind = DrivingObjectKind::kRoad;
  std::string name;  // e.g. "car 3"
};

struct DrivingPart {
  int id = 0;  // >= 1; parts[id - 1]; 0 is the sky (no part)
  int object_id = 0;
  DrivingPartKind kind = DrivingPartKind::kRoadSurface;
  std::string name;           // e.g. "car 3 windscreen"
  float reflectivity = 0.2f;  // 0..1: paint and signs bright, asphalt dark
  LidarResponse lidar = LidarResponse::kSolid;
  double return_probability = 1.0;                 // kSparse only
  cv::Vec3f colour = cv::Vec3f(0.5f, 0.5f, 0.5f);  // BGR, 0..1
  float texture_amplitude = 0.1f;                  // relative brightness variation of the surface
  float texture_scale_m = 0.5f;                    // size of its features
};

enum class DrivingShape { kPolygon, kConvexSolid, kCylinder, kEllipsoid };

// One primitive of the world, lidar frame.
struct DrivingPrimitive {
  DrivingShape shape = DrivingShape::kPolygon;
  int part_id = 0;  // kConvexSolid: the part of faces without face_part_ids
  // kPolygon: a planar convex polygon, vertices counter-clockwise about
  // `normal`; kConvexSolid: its corners (for the bounds only).
  std::vector<Eigen::Vector3d> vertices;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> edge_normals;  // kPolygon: in-plane, inwards (derived)
  // kConvexSolid: {x : plane_normals[i] . x <= plane_offsets[i]} (outward
  // unit normals); face i belongs to face_part_ids[i].
  std::vector<Eigen::Vector3d> plane_normals;
  std::vector<double> plane_offsets;
  std::vector<int> face_part_ids;
  // kCylinder: the axis from `centre` along the unit `axis` for `length`,
  // capped, of `radius`; kEllipsoid: `centre`, semi-axes along the columns
  // of `rotation` with lengths `radii`.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius = 0.0, length = 0.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();
};

struct DrivingHit {
  double t = 0.0;                                     // entry distance along the (unit) ray
  double t_exit = 0.0;                                // exit distance (equal to t for polygons)
  int part_id = 0;                                    // of the face hit
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // outward, unit
};

// The first intersection of the ray origin + t dir (unit dir), t in
// (t_min, t_max), with the primitive's surface (polygons from either side);
// false when none. A ray starting inside a solid finds its exit.
bool IntersectPrimitive(const DrivingPrimitive& primitive, const Eigen::Vector3d& origin,
                        const Eigen::Vector3d& dir, double t_min, double t_max, DrivingHit* hit);

// Distance from p to the primitive's surface (exact for polygons, cylinders'
// sides, solids' faces away from their edges; to first order for
// ellipsoids); negative inside solids, cylinders and ellipsoids.
double SignedDistanceToPrimitive(const DrivingPrimitive& primitive, const Eigen::Vector3d& p);

struct DrivingMaskOptions {
  // Per visible object: shown whole (e.g. a car with its windows, a pole
  // with its sign), or over-segmented into its parts, or both.
  double whole_probability = 0.6;
  double parts_probability = 0.4;
  // Per pair of neighbouring parked cars, and per bush next to a kerb: one
  // union mask instead of their own.
  double union_probability = 0.3;
  // Share of masks with a noisy outline: a dilation or erosion by 1..
  // max_boundary_px pixels, then up to max_flip_percent of the area flipped
  // along the outline (ApplyMaskNoise).
  double noisy_share = 0.5;
  int max_boundary_px = 3;
  double max_flip_percent = 1.5;
  int junk_masks = 3;        // small blobs that match nothing in particular
  int max_window_masks = 6;  // a facade's windows with masks of their own, at most
  bool sky = true;
  int min_pixels = 100;  // smaller masks are dropped
};

struct DrivingSceneOptions {
  uint64_t seed = 1;
  DrivingSensor sensor = DrivingSensor::kPandar64;
  // "pinhole", "pinhole-distorted", "fisheye" (MakeSynthCamera; "unified",
  // "ocam" and camera files work too). "pinhole" at 1242 x 375 is KITTI's
  // odometry camera (fx = fy = 718.856, cx = 607.1928, cy = 185.2157).
  std::string camera = "pinhole-distorted";
  int width = 1920;  // pinhole kinds
  int height = 1200;
  double range_noise_m = 0.02;  // 1 sigma, Gaussian truncated at 4 sigma, along the ray
  double max_range_m = 120.0;
  int num_cars = 12;
  int num_facades = 10;
  int num_poles = 8;
  int num_trees = 6;
  int num_bushes = 4;
  double gantry_probability = 0.25;
  // The start: rotated exactly initial_angle_deg about a random axis, its
  // camera centre exactly initial_distance_m from the truth's, random direction.
  double initial_angle_deg = 3.0;
  double initial_distance_m = 0.2;
  DrivingMaskOptions masks;
  // When set, the rig (truth) instead of the random one.
  std::optional<Rigid3d> cam_from_lidar;
};

enum class DrivingMaskKind { kWholeObject, kPart, kUnion, kSky, kJunk };

// What a mask was made of.
struct DrivingMaskTruth {
  DrivingMaskKind kind = DrivingMaskKind::kWholeObject;
  std::vector<int> object_ids;  // objects it covers, whole or in part (kJunk: those under it)
  std::vector<int> part_ids;    // the parts whose visible pixels made it; empty for sky and junk
  int boundary_px = 0;          // > 0 dilated, < 0 eroded by that many pixels
  double flip_percent = 0.0;
  std::string description;  // e.g. "car 3 windscreen", "road piece 2"
};

struct DrivingScene {
  DrivingSensor sensor = DrivingSensor::kPandar64;
  SpinningLidarOptions lidar;  // the sensor model used
  Camera camera;
  Rigid3d cam_from_lidar;          // truth
  Rigid3d initial_cam_from_lidar;  // start
  double lidar_height_m = 1.8;     // above the road
  // intensity (0..255; hdl64 KITTI reflectance 0..1) and ring (not for
  // hdl64), in the order of the header comment.
  PointCloud cloud;
  std::vector<int> point_object, point_part, point_primitive;  // per point
  std::vector<DrivingObject> objects;
  std::vector<DrivingPart> parts;
  std::vector<DrivingPrimitive> primitives;  // lidar frame
  cv::Mat3b image;                           // BGR
  cv::Mat1i pixel_part;  // the part each pixel sees; 0 sky, -1 outside the camera's field of view
  std::vector<std::string> mask_names;  // "000.png", ...
  std::vector<cv::Mat1b> masks;         // 0 / 255, image size
  std::vector<DrivingMaskTruth> mask_truth;
};

// Throws regcal::Error on unusable options (the message names the option).
DrivingScene GenerateDrivingScene(const DrivingSceneOptions& options);

// Writes the scene under `folder` (created when missing), every file atomically:
//   - kRegcal: camera.json, cloud.pcd (cloud.bin for hdl64), image.png,
//     masks/NNN.png, truth.json and initial.json ({"cam_from_lidar": 4x4});
//   - kKitti: KITTI odometry's layout: calib.txt (P0..P3 and Tr, 12 numbers
//     each in %.12e; P_k = K [I | b_k] with b_0 = 0, b_1 = (-0.54, 0, 0),
//     b_2 = (0.06, 0, 0), b_3 = (-0.47, 0, 0) m as KITTI's rectified
//     cameras, so camera 2's centre is 6 cm left of camera 0's; Tr =
//     cam0_from_velo), image_2/000000.png, velodyne/000000.bin, masks/,
//     truth.json and initial.json of camera 2 (cam2_from_velo = [I | b_2] Tr).
//     The camera must be an undistorted pinhole (regcal::Error otherwise);
//   - kKittiRaw: KITTI raw data's layout with the scene's camera as camera 2
//     unrectified: calib_cam_to_cam.txt (S_0i, K_0i, D_0i, R_0i, T_0i and the
//     rectified S_rect_0i, R_rect_00 = I, P_rect_0i = K [I | b_i]; camera 2 is
//     the scene's camera, turned by 0.3 deg from camera 0 and 6 cm left of it,
//     the others share its K without distortion), calib_velo_to_cam.txt (R, T:
//     cam0_from_velo = [R_02 | T_02]^-1 cam2_from_velo),
//     image_02/data/0000000000.png, velodyne_points/data/0000000000.bin,
//     masks/, truth.json and initial.json of camera 2. The camera must be a
//     pinhole (distorted or not).
void WriteDrivingScene(const DrivingScene& scene, const std::string& folder,
                       DrivingSceneFormat format);

}  // namespace regcal
