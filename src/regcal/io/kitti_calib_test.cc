// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// KITTI's calibration files as KITTI writes them (%e numbers), through the
// camera reader and the pose reader.
#include "regcal/io/kitti_calib.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using test::ErrorMessage;
using test::TempDir;
using test::WriteFile;
using Matrix34d = Eigen::Matrix<double, 3, 4>;

// KITTI odometry, sequences/00/calib.txt, byte for byte.
const char* kOdometry00 =
    "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 3.779761000000e-03\n"
    "P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 4.915215000000e-03\n"
    "Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 "
    "-7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 "
    "9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01\n";

// CalibAnything's data/kitti/2/calib.txt (PJLab-ADG/SensorsCalibration,
// lidar2camera/auto_calib_v2.0), byte for byte: sequence 00's P2 and Tr.
const char* kCalibAnythingKitti =
    "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 3.779761000000e-03\n"
    "D: 0\n"
    "Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 "
    "-7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 "
    "9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01\n";

// KITTI raw data, 2011_09_26/calib_cam_to_cam.txt and calib_velo_to_cam.txt.
const char* kRawCamToCam =
    "calib_time: 09-Jan-2012 13:57:47\n"
    "corner_dist: 9.950000e-02\n"
    "S_00: 1.392000e+03 5.120000e+02\n"
    "K_00: 9.842439e+02 0.000000e+00 6.900000e+02 0.000000e+00 9.808141e+02 2.331966e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_00: -3.728755e-01 2.037299e-01 2.219027e-03 1.383707e-03 -7.233722e-02\n"
    "R_00: 1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "T_00: 2.573699e-16 -1.059758e-16 1.614870e-16\n"
    "S_rect_00: 1.242000e+03 3.750000e+02\n"
    "R_rect_00: 9.999239e-01 9.837760e-03 -7.445048e-03 -9.869795e-03 9.999421e-01 "
    "-4.278459e-03 7.402527e-03 4.351614e-03 9.999631e-01\n"
    "P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 "
    "1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "S_01: 1.392000e+03 5.120000e+02\n"
    "K_01: 9.895267e+02 0.000000e+00 7.020000e+02 0.000000e+00 9.878386e+02 2.455590e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_01: -3.644661e-01 1.790019e-01 1.148107e-03 -6.298563e-04 -5.314062e-02\n"
    "R_01: 9.993513e-01 1.860866e-02 -3.083487e-02 -1.887662e-02 9.997863e-01 -8.421873e-03 "
    "3.067156e-02 8.998467e-03 9.994890e-01\n"
    "T_01: -5.370000e-01 4.822061e-03 -1.252488e-02\n"
    "S_rect_01: 1.242000e+03 3.750000e+02\n"
    "R_rect_01: 9.996878e-01 -8.976826e-03 2.331651e-02 8.876121e-03 9.999508e-01 "
    "4.418952e-03 -2.335503e-02 -4.210612e-03 9.997184e-01\n"
    "P_rect_01: 7.215377e+02 0.000000e+00 6.095593e+02 -3.875744e+02 0.000000e+00 "
    "7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 "
    "0.000000e+00\n"
    "S_02: 1.392000e+03 5.120000e+02\n"
    "K_02: 9.597910e+02 0.000000e+00 6.960217e+02 0.000000e+00 9.569251e+02 2.241806e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_02: -3.691481e-01 1.968681e-01 1.353473e-03 5.677587e-04 -6.770705e-02\n"
    "R_02: 9.999758e-01 -5.267463e-03 -4.552439e-03 5.251945e-03 9.999804e-01 -3.413835e-03 "
    "4.570332e-03 3.389843e-03 9.999838e-01\n"
    "T_02: 5.956621e-02 2.900141e-04 2.577209e-03\n"
    "S_rect_02: 1.242000e+03 3.750000e+02\n"
    "R_rect_02: 9.998817e-01 1.511453e-02 -2.841595e-03 -1.511724e-02 9.998853e-01 "
    "-9.338510e-04 2.827154e-03 9.766976e-04 9.999955e-01\n"
    "P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.485728e+01 0.000000e+00 "
    "7.215377e+02 1.728540e+02 2.163791e-01 0.000000e+00 0.000000e+00 1.000000e+00 "
    "2.745884e-03\n"
    "S_03: 1.392000e+03 5.120000e+02\n"
    "K_03: 9.037596e+02 0.000000e+00 6.957519e+02 0.000000e+00 9.019653e+02 2.242509e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_03: -3.639558e-01 1.788651e-01 6.029694e-04 -3.922424e-04 -5.382460e-02\n"
    "R_03: 9.995599e-01 1.699522e-02 -2.431313e-02 -1.704422e-02 9.998531e-01 -1.809756e-03 "
    "2.427880e-02 2.223358e-03 9.997028e-01\n"
    "T_03: -4.731050e-01 5.551470e-03 -5.250882e-03\n"
    "S_rect_03: 1.242000e+03 3.750000e+02\n"
    "R_rect_03: 9.998321e-01 -7.193136e-03 1.685599e-02 7.232804e-03 9.999712e-01 "
    "-2.293585e-03 -1.683901e-02 2.415116e-03 9.998553e-01\n"
    "P_rect_03: 7.215377e+02 0.000000e+00 6.095593e+02 -3.395242e+02 0.000000e+00 "
    "7.215377e+02 1.728540e+02 2.199936e+00 0.000000e+00 0.000000e+00 1.000000e+00 "
    "2.729905e-03\n";

const char* kRawVeloToCam =
    "calib_time: 15-Mar-2012 11:37:16\n"
    "R: 7.533745e-03 -9.999714e-01 -6.166020e-04 1.480249e-02 7.280733e-04 -9.998902e-01 "
    "9.998621e-01 7.523790e-03 1.480755e-02\n"
    "T: -4.069766e-03 -7.631618e-02 -2.717806e-01\n"
    "delta_f: 0.000000e+00 0.000000e+00\n"
    "delta_c: 0.000000e+00 0.000000e+00\n";

// The object benchmark's calib/NNNNNN.txt layout (%.12e), holding the
// 2011_09_26 numbers above.
const char* kObject =
    "P0: 7.215377000000e+02 0.000000000000e+00 6.095593000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 7.215377000000e+02 1.728540000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P1: 7.215377000000e+02 0.000000000000e+00 6.095593000000e+02 -3.875744000000e+02 "
    "0.000000000000e+00 7.215377000000e+02 1.728540000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P2: 7.215377000000e+02 0.000000000000e+00 6.095593000000e+02 4.485728000000e+01 "
    "0.000000000000e+00 7.215377000000e+02 1.728540000000e+02 2.163791000000e-01 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 2.745884000000e-03\n"
    "P3: 7.215377000000e+02 0.000000000000e+00 6.095593000000e+02 -3.395242000000e+02 "
    "0.000000000000e+00 7.215377000000e+02 1.728540000000e+02 2.199936000000e+00 "
    "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 2.729905000000e-03\n"
    "R0_rect: 9.999239000000e-01 9.837760000000e-03 -7.445048000000e-03 -9.869795000000e-03 "
    "9.999421000000e-01 -4.278459000000e-03 7.402527000000e-03 4.351614000000e-03 "
    "9.999631000000e-01\n"
    "Tr_velo_to_cam: 7.533745000000e-03 -9.999714000000e-01 -6.166020000000e-04 "
    "-4.069766000000e-03 1.480249000000e-02 7.280733000000e-04 -9.998902000000e-01 "
    "-7.631618000000e-02 9.998621000000e-01 7.523790000000e-03 1.480755000000e-02 "
    "-2.717806000000e-01\n"
    "Tr_imu_to_velo: 9.999976000000e-01 7.553071000000e-04 -2.035826000000e-03 "
    "-8.086759000000e-01 -7.854027000000e-04 9.998898000000e-01 -1.482298000000e-02 "
    "3.195559000000e-01 2.024406000000e-03 1.482454000000e-02 9.998881000000e-01 "
    "-7.997231000000e-01\n"
    "\n";

// The numbers of line `key` of `text` as a rows x cols matrix (test-side
// parsing, independent of the reader).
Eigen::MatrixXd LineMatrix(const std::string& text, const std::string& key, int rows, int cols) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) != 0) continue;
    std::istringstream numbers(line.substr(key.size() + 1));
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) numbers >> m(r, c);
    }
    return m;
  }
  ADD_FAILURE() << key << " not in the text";
  return Eigen::MatrixXd::Zero(rows, cols);
}

Eigen::Matrix4d Homogeneous34(const Eigen::MatrixXd& m) {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topRows<3>() = m;
  return h;
}

Eigen::Matrix4d Homogeneous33(const Eigen::MatrixXd& r) {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topLeftCorner<3, 3>() = r;
  return h;
}

// cam_rect_from_velo = [I | K^-1 P[:, 3]] * rect_from_cam0 * cam0_from_velo,
// written out.
Eigen::Matrix4d HandProduct(const Eigen::MatrixXd& p, const Eigen::Matrix4d& rect_from_cam0,
                            const Eigen::Matrix4d& cam0_from_velo) {
  Eigen::Matrix4d shift = Eigen::Matrix4d::Identity();
  shift.topRightCorner<3, 1>() = p.leftCols(3).inverse() * p.col(3);
  return shift * rect_from_cam0 * cam0_from_velo;
}

// regcal holds a pose's rotation as a rotation: the residual of KITTI's own
// rotations (orthonormal to ~5e-8 in the odometry files, ~1e-7 in the raw
// ones) is removed on reading, which moves a matrix entry by about as much
// and a projected point by ~1e-5 pixels.
constexpr double kEntryTolerance = 2e-7;
constexpr double kPixelTolerance = 1e-4;

// The devkit's projection y = P R_rect Tr x of a few lidar points, against
// the camera and pose regcal read: K (R x + t).
void ExpectSameProjection(const Camera& camera, const Rigid3d& cam_from_lidar,
                          const Eigen::MatrixXd& p, const Eigen::Matrix4d& rect_from_velo) {
  for (const Eigen::Vector3d& point :
       {Eigen::Vector3d(10, 2, -1), Eigen::Vector3d(25, -6, 0.5), Eigen::Vector3d(6, 0.3, 1.2)}) {
    const Eigen::Vector3d y = p * rect_from_velo * point.homogeneous();
    const Eigen::Vector3d in_cam = cam_from_lidar * point;
    const Eigen::Vector3d ours = camera.K() * in_cam;
    EXPECT_NEAR(ours.x() / ours.z(), y.x() / y.z(), kPixelTolerance) << point.transpose();
    EXPECT_NEAR(ours.y() / ours.z(), y.y() / y.z(), kPixelTolerance) << point.transpose();
  }
}

TEST(KittiCalib, OdometrySequence00Camera2IsTheHandProduct) {
  TempDir dir;
  const std::string path = dir / "calib.txt";
  WriteFile(path, kOdometry00);
  const Eigen::MatrixXd p2 = LineMatrix(kOdometry00, "P2", 3, 4);
  const Eigen::Matrix4d tr = Homogeneous34(LineMatrix(kOdometry00, "Tr", 3, 4));

  const Rigid3d cam2_from_velo = ReadCamFromLidar(path);
  const Eigen::Matrix4d expected = HandProduct(p2, Eigen::Matrix4d::Identity(), tr);
  EXPECT_LT((cam2_from_velo.ToMatrix4() - expected).cwiseAbs().maxCoeff(), kEntryTolerance)
      << cam2_from_velo.ToMatrix4() << "\nexpected\n"
      << expected;

  // Camera 2 sits about 6 cm right of camera 0: b_2 = K^-1 P2[:, 3].
  const Eigen::Vector3d baseline = SplitProjection(p2, "P2").baseline;
  EXPECT_NEAR(baseline.norm(), 0.060, 0.001);
  EXPECT_NEAR(baseline.x(), 0.0599386, 1e-6);
  EXPECT_NEAR(baseline.y(), -0.0011312, 1e-6);
  EXPECT_NEAR(baseline.z(), 0.0037798, 1e-6);
  EXPECT_NEAR((cam2_from_velo.translation - Rigid3d::FromMatrix4(tr).translation).norm(), 0.060,
              0.001);

  // The camera: P2's pinhole, undistorted, the size given (odometry files
  // hold none).
  const Camera camera = ReadCamera(path, 1241, 376);
  EXPECT_EQ(camera.model_id, CameraModelId::kPinhole);
  EXPECT_EQ(camera.width, 1241);
  EXPECT_EQ(camera.height, 376);
  EXPECT_DOUBLE_EQ(camera.K()(0, 0), 718.856);
  EXPECT_DOUBLE_EQ(camera.K()(1, 1), 718.856);
  EXPECT_DOUBLE_EQ(camera.K()(0, 2), 607.1928);
  EXPECT_DOUBLE_EQ(camera.K()(1, 2), 185.2157);
  for (const double d : camera.OpenCvDistortion()) EXPECT_EQ(d, 0.0);
  ExpectSameProjection(camera, cam2_from_velo, p2, tr);
}

TEST(KittiCalib, OdometryCameraIsSelectable) {
  TempDir dir;
  const std::string path = dir / "calib.txt";
  WriteFile(path, kOdometry00);
  const Eigen::Matrix4d tr = Homogeneous34(LineMatrix(kOdometry00, "Tr", 3, 4));
  const Rigid3d velo_in_cam0 = Rigid3d::FromMatrix4(tr);
  // Camera 0 is Tr itself; 1 is the grey right camera, 0.537 m to the right.
  EXPECT_LT((ReadCamFromLidar(path, KittiOptions{0}).ToMatrix4() - tr).cwiseAbs().maxCoeff(),
            kEntryTolerance);
  const Rigid3d cam1_from_velo = ReadCamFromLidar(path, KittiOptions{1});
  EXPECT_NEAR(cam1_from_velo.translation.x() - velo_in_cam0.translation.x(), -0.5371657, 1e-6);
  for (int camera = 0; camera < 4; ++camera) {
    const Eigen::MatrixXd p = LineMatrix(kOdometry00, "P" + std::to_string(camera), 3, 4);
    const Rigid3d pose = ReadCamFromLidar(path, KittiOptions{camera});
    EXPECT_LT(
        (pose.ToMatrix4() - HandProduct(p, Eigen::Matrix4d::Identity(), tr)).cwiseAbs().maxCoeff(),
        kEntryTolerance)
        << "camera " << camera;
    ExpectSameProjection(ReadCamera(path, 1241, 376, KittiOptions{camera}), pose, p, tr);
  }
}

TEST(KittiCalib, RawPairEitherFileGivesCameraAndPose) {
  TempDir dir;
  WriteFile(dir / "calib_cam_to_cam.txt", kRawCamToCam);
  WriteFile(dir / "calib_velo_to_cam.txt", kRawVeloToCam);
  const Eigen::MatrixXd p2 = LineMatrix(kRawCamToCam, "P_rect_02", 3, 4);
  const Eigen::Matrix4d r_rect = Homogeneous33(LineMatrix(kRawCamToCam, "R_rect_00", 3, 3));
  Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
  tr.topLeftCorner<3, 3>() = LineMatrix(kRawVeloToCam, "R", 3, 3);
  tr.topRightCorner<3, 1>() = LineMatrix(kRawVeloToCam, "T", 3, 1);
  const Eigen::Matrix4d expected = HandProduct(p2, r_rect, tr);

  for (const char* name : {"calib_cam_to_cam.txt", "calib_velo_to_cam.txt"}) {
    const Rigid3d cam2_from_velo = ReadCamFromLidar(dir / name);
    // The rotations of these files carry 7 digits: rigid to ~1e-7.
    EXPECT_LT((cam2_from_velo.ToMatrix4() - expected).cwiseAbs().maxCoeff(), kEntryTolerance)
        << name;
    // S_rect_02 gives the size, whatever the hint.
    const Camera camera = ReadCamera(dir / name, 640, 480);
    EXPECT_EQ(camera.width, 1242) << name;
    EXPECT_EQ(camera.height, 375) << name;
    EXPECT_DOUBLE_EQ(camera.K()(0, 0), 721.5377);
    EXPECT_DOUBLE_EQ(camera.K()(1, 2), 172.854);
    ExpectSameProjection(camera, cam2_from_velo, p2, r_rect * tr);
  }
  EXPECT_TRUE(CameraFileHoldsImageSize(dir / "calib_cam_to_cam.txt"));
  // Camera 3 of the same pair.
  const Eigen::MatrixXd p3 = LineMatrix(kRawCamToCam, "P_rect_03", 3, 4);
  EXPECT_LT((ReadCamFromLidar(dir / "calib_cam_to_cam.txt", KittiOptions{3}).ToMatrix4() -
             HandProduct(p3, r_rect, tr))
                .cwiseAbs()
                .maxCoeff(),
            kEntryTolerance);
}

TEST(KittiCalib, ObjectFileAppliesR0RectLikeTheRawPair) {
  TempDir dir;
  WriteFile(dir / "000000.txt", kObject);
  WriteFile(dir / "calib_cam_to_cam.txt", kRawCamToCam);
  WriteFile(dir / "calib_velo_to_cam.txt", kRawVeloToCam);
  const Rigid3d from_object = ReadCamFromLidar(dir / "000000.txt");
  const Rigid3d from_raw = ReadCamFromLidar(dir / "calib_cam_to_cam.txt");
  EXPECT_LT(RotationErrorDeg(from_object, from_raw), 1e-6);
  EXPECT_LT(TranslationError(from_object, from_raw), 1e-9);
  // R0_rect turns the pose by about 0.8 degrees: leaving it out would show.
  const Eigen::Matrix4d tr = Homogeneous34(LineMatrix(kObject, "Tr_velo_to_cam", 3, 4));
  const Eigen::MatrixXd p2 = LineMatrix(kObject, "P2", 3, 4);
  const Rigid3d without_rect =
      Rigid3d::FromMatrix4(HandProduct(p2, Eigen::Matrix4d::Identity(), tr));
  EXPECT_GT(RotationErrorDeg(from_object, without_rect), 0.5);
  EXPECT_FALSE(CameraFileHoldsImageSize(dir / "000000.txt"));
}

TEST(KittiCalib, CalibAnythingKittiFileTakesTheImageBesideIt) {
  TempDir dir;
  const std::string path = dir / "calib.txt";
  WriteFile(path, kCalibAnythingKitti);
  const std::string message = ErrorMessage([&]() { ReadCamera(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "image size");
  cv::imwrite(dir / "calib.png", cv::Mat3b(375, 1242, cv::Vec3b(0, 0, 0)));
  const Camera camera = ReadCamera(path);
  EXPECT_EQ(camera.width, 1242);
  EXPECT_EQ(camera.height, 375);
  EXPECT_DOUBLE_EQ(camera.K()(0, 0), 718.856);
  // The same numbers as sequence 00's P2 and Tr: the same camera 2 pose.
  WriteFile(dir / "odometry.txt", kOdometry00);
  const Rigid3d pose = ReadCamFromLidar(path);
  EXPECT_LT(
      (pose.ToMatrix4() - ReadCamFromLidar(dir / "odometry.txt").ToMatrix4()).cwiseAbs().maxCoeff(),
      1e-12);
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadCamFromLidar(path, KittiOptions{0}); }), "P0:");
}

TEST(KittiCalib, RecognisedByContent) {
  EXPECT_TRUE(IsKittiCalibrationText(kOdometry00));
  EXPECT_TRUE(IsKittiCalibrationText(kCalibAnythingKitti));
  EXPECT_TRUE(IsKittiCalibrationText(kRawCamToCam));
  EXPECT_TRUE(IsKittiCalibrationText(kRawVeloToCam));
  EXPECT_TRUE(IsKittiCalibrationText(kObject));
  EXPECT_FALSE(
      IsKittiCalibrationText("K: 1 0 2 0 1 3 0 0 1\nD: 0 0 0 0\nT: 1 0 0 0 0 1 0 0 0 0 1 0\n"));
  EXPECT_FALSE(IsKittiCalibrationText("{\"cam_from_lidar\": []}"));
}

// Replaces the line starting with `key:` by `line` (removes it when empty).
std::string WithLine(const std::string& text, const std::string& key, const std::string& line) {
  std::istringstream in(text);
  std::string out;
  for (std::string l; std::getline(in, l);) {
    if (l.rfind(key + ":", 0) == 0) {
      if (!line.empty()) out += line + "\n";
      continue;
    }
    out += l + "\n";
  }
  return out;
}

TEST(KittiCalib, BadFilesGiveOneErrorNamingFileAndKey) {
  TempDir dir;
  const std::string path = dir / "calib.txt";
  auto pose_error = [&](const std::string& text, int camera = 2) {
    WriteFile(path, text);
    return ErrorMessage([&]() { ReadCamFromLidar(path, KittiOptions{camera}); });
  };
  auto camera_error = [&](const std::string& text, int camera = 2) {
    WriteFile(path, text);
    return ErrorMessage([&]() { ReadCamera(path, 1241, 376, KittiOptions{camera}); });
  };

  std::string message = pose_error(WithLine(kOdometry00, "Tr", ""));
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "'Tr:'");

  const std::string eleven =
      "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 "
      "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 "
      "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00";
  for (const std::string& m : {camera_error(WithLine(kOdometry00, "P2", eleven)),
                               pose_error(WithLine(kOdometry00, "P2", eleven))}) {
    EXPECT_CONTAINS(m, path);
    EXPECT_CONTAINS(m, "'P2:' holds 11 numbers but must hold 12");
  }

  // Tr scaled by 2: not rigid.
  message = pose_error(
      WithLine(kOdometry00, "Tr",
               "Tr: 8.553604771168e-04 -1.999934496989e+00 -1.616898336694e-02 -1.198459927713e-02 "
               "-1.442125301499e-02 1.616239694329e-02 -1.999882632901e+00 -5.403984729748e-02 "
               "1.999947729181e+00 9.718971620780e-04 -1.441386738484e-02 -2.921968648686e-01"));
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "'Tr:'");
  EXPECT_CONTAINS(message, "not a rigid transform");

  // A camera the file does not hold, and one KITTI does not have.
  message = camera_error(kCalibAnythingKitti, 3);
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "'P3:'");
  EXPECT_CONTAINS(message, "holds camera 2");
  EXPECT_CONTAINS(pose_error(kCalibAnythingKitti, 3), "'P3:'");
  EXPECT_CONTAINS(camera_error(kOdometry00, 5), "choose 0..3");

  // A number that is not one.
  EXPECT_CONTAINS(camera_error(WithLine(kCalibAnythingKitti, "D", "D: 0 zero")), "'zero' in D");
  EXPECT_CONTAINS(pose_error(WithLine(kOdometry00, "P0", "P0: 7.1e+02 x"), 0), "'x' in P0");

  // A projection whose left 3x3 is no K.
  message =
      camera_error(WithLine(kOdometry00, "P2",
                            "P2: 7.188560000000e+02 0 6.071928000000e+02 0 0 7.188560000000e+02 "
                            "1.852157000000e+02 0 1 0 1 0"));
  EXPECT_CONTAINS(message, "'P2:'");
  EXPECT_CONTAINS(message, "rectified projection");
}

TEST(KittiCalib, RawPairHalfAloneIsRefusedNamingTheOtherHalf) {
  TempDir dir;
  WriteFile(dir / "calib_cam_to_cam.txt", kRawCamToCam);
  // The camera needs only calib_cam_to_cam.txt; the pose needs both.
  EXPECT_EQ(ReadCamera(dir / "calib_cam_to_cam.txt").width, 1242);
  std::string message = ErrorMessage([&]() { ReadCamFromLidar(dir / "calib_cam_to_cam.txt"); });
  EXPECT_CONTAINS(message, dir / "calib_cam_to_cam.txt");
  EXPECT_CONTAINS(message, "calib_velo_to_cam.txt");
  fs::remove(dir / "calib_cam_to_cam.txt");
  WriteFile(dir / "calib_velo_to_cam.txt", kRawVeloToCam);
  message = ErrorMessage([&]() { ReadCamera(dir / "calib_velo_to_cam.txt"); });
  EXPECT_CONTAINS(message, "calib_cam_to_cam.txt");
  // A calib_cam_to_cam.txt without R_rect_00 cannot give the pose.
  WriteFile(dir / "calib_cam_to_cam.txt", WithLine(kRawCamToCam, "R_rect_00", ""));
  message = ErrorMessage([&]() { ReadCamFromLidar(dir / "calib_velo_to_cam.txt"); });
  EXPECT_CONTAINS(message, "'R_rect_00:'");
}

// The tracking benchmark's calib/NNNN.txt: the object layout with "R_rect"
// and "Tr_velo_cam" (and "Tr_imu_velo") written without a ':'.
std::string TrackingLayout(const std::string& object) {
  std::string text = object;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"R0_rect: ", "R_rect "},
                                 {"Tr_velo_to_cam: ", "Tr_velo_cam "},
                                 {"Tr_imu_to_velo: ", "Tr_imu_velo "}}) {
    const size_t at = text.find(from);
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

TEST(KittiCalib, TrackingFileGivesTheObjectFilesPose) {
  TempDir dir;
  WriteFile(dir / "0000.txt", TrackingLayout(kObject));
  WriteFile(dir / "calib_cam_to_cam.txt", kRawCamToCam);
  WriteFile(dir / "calib_velo_to_cam.txt", kRawVeloToCam);
  EXPECT_TRUE(IsKittiCalibrationText(TrackingLayout(kObject)));
  const Rigid3d from_tracking = ReadCamFromLidar(dir / "0000.txt");
  const Rigid3d from_raw = ReadCamFromLidar(dir / "calib_cam_to_cam.txt");
  EXPECT_LT(RotationErrorDeg(from_tracking, from_raw), 1e-6);
  EXPECT_LT(TranslationError(from_tracking, from_raw), 1e-9);
  EXPECT_DOUBLE_EQ(ReadCamera(dir / "0000.txt", 1242, 375).K()(0, 0), 721.5377);
  // Both spellings of the rectifying rotation in one file are refused.
  WriteFile(dir / "both.txt", TrackingLayout(kObject) + "R0_rect: 1 0 0 0 1 0 0 0 1\n");
  const std::string message = ErrorMessage([&]() { ReadCamFromLidar(dir / "both.txt"); });
  EXPECT_CONTAINS(message, dir / "both.txt");
  EXPECT_CONTAINS(message, "keep one");
}

TEST(KittiCalib, UnrectifiedCameraOfTheRawPair) {
  TempDir dir;
  WriteFile(dir / "calib_cam_to_cam.txt", kRawCamToCam);
  WriteFile(dir / "calib_velo_to_cam.txt", kRawVeloToCam);
  const KittiOptions unrectified{2, false};
  const Camera camera = ReadCamera(dir / "calib_cam_to_cam.txt", 640, 480, unrectified);
  EXPECT_EQ(camera.width, 1392);  // S_02, whatever the hint
  EXPECT_EQ(camera.height, 512);
  EXPECT_DOUBLE_EQ(camera.K()(0, 0), 959.791);
  EXPECT_DOUBLE_EQ(camera.K()(1, 1), 956.9251);
  EXPECT_DOUBLE_EQ(camera.K()(0, 2), 696.0217);
  const Eigen::MatrixXd d = LineMatrix(kRawCamToCam, "D_02", 1, 5);
  const std::vector<double> distortion = camera.OpenCvDistortion();
  ASSERT_EQ(distortion.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(distortion[i], d(0, i));

  // Rectification turns each camera about its own centre: the unrectified
  // and the rectified camera 2 sit at one place in the sweep (to the
  // millimetres by which KITTI's stereo and rectification estimates differ)
  // and look about the same way (rectification turns by about a degree).
  const Rigid3d unrectified_from_velo =
      ReadCamFromLidar(dir / "calib_velo_to_cam.txt", unrectified);
  const Rigid3d rectified_from_velo = ReadCamFromLidar(dir / "calib_velo_to_cam.txt");
  const Eigen::Vector3d centre_unrectified = unrectified_from_velo.Inverse().translation;
  const Eigen::Vector3d centre_rectified = rectified_from_velo.Inverse().translation;
  EXPECT_LT((centre_unrectified - centre_rectified).norm(), 0.005);
  EXPECT_LT(RotationErrorDeg(unrectified_from_velo, rectified_from_velo), 2.0);
  // Unrectified camera 0 is calib_velo_to_cam.txt's camera 0 (R_00 = I, T_00 = 0).
  Eigen::Matrix4d velo_to_cam0 = Eigen::Matrix4d::Identity();
  velo_to_cam0.topLeftCorner<3, 3>() = LineMatrix(kRawVeloToCam, "R", 3, 3);
  velo_to_cam0.topRightCorner<3, 1>() = LineMatrix(kRawVeloToCam, "T", 3, 1);
  EXPECT_LT((ReadCamFromLidar(dir / "calib_cam_to_cam.txt", KittiOptions{0, false}).ToMatrix4() -
             velo_to_cam0)
                .cwiseAbs()
                .maxCoeff(),
            1e-6);  // KITTI prints 7 digits: R is orthonormal to about 1e-7

  // Only the raw data describe unrectified images.
  WriteFile(dir / "calib.txt", kOdometry00);
  for (const std::string& message :
       {ErrorMessage([&]() { ReadCamera(dir / "calib.txt", 1241, 376, unrectified); }),
        ErrorMessage([&]() { ReadCamFromLidar(dir / "calib.txt", unrectified); })}) {
    EXPECT_CONTAINS(message, dir / "calib.txt");
    EXPECT_CONTAINS(message, "calib_cam_to_cam.txt");
    EXPECT_CONTAINS(message, "--kitti-unrectified");
  }
  WriteFile(dir / "calib_cam_to_cam.txt", WithLine(kRawCamToCam, "K_02", ""));
  EXPECT_CONTAINS(
      ErrorMessage([&]() { ReadCamera(dir / "calib_cam_to_cam.txt", 0, 0, unrectified); }),
      "'K_02:'");
}

}  // namespace
}  // namespace regcal
