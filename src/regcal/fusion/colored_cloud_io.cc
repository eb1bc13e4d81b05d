// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/fusion/colored_cloud_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {
namespace {

void CheckSizes(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                const FusedCloud& fused) {
  if (fused.rgb.size() != points.size() || fused.visible.size() != points.size()) {
    std::ostringstream s;
    s << "cannot write '" << path << "': " << points.size() << " points but " << fused.rgb.size()
      << " colours and " << fused.visible.size() << " visibility flags";
    throw Error(s.str());
  }
}

// Little-endian bytes of a float (IEEE 754 binary32) at `out`.
void PutFloatLe(float value, unsigned char* out) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  for (int k = 0; k < 4; ++k) out[k] = static_cast<unsigned char>(bits >> (8 * k));
}

}  // namespace

void WriteColoredPly(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                     const FusedCloud& fused) {
  CheckSizes(path, points, fused);
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment regcal fuse: colour from the image, "
            "visible = 1 when the camera sees the point\nelement vertex "
         << points.size()
         << "\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "property uchar visible\nend_header\n";
  constexpr size_t kRecord = 16;
  std::string body(points.size() * kRecord, '\0');
  unsigned char* data = reinterpret_cast<unsigned char*>(body.data());
  for (size_t i = 0; i < points.size(); ++i) {
    unsigned char* r = data + i * kRecord;
    for (int k = 0; k < 3; ++k) PutFloatLe(static_cast<float>(points[i][k]), r + 4 * k);
    r[12] = fused.rgb[i][0];
    r[13] = fused.rgb[i][1];
    r[14] = fused.rgb[i][2];
    r[15] = fused.visible[i] ? 1 : 0;
  }
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << header.str();
    f.write(body.data(), static_cast<std::streamsize>(body.size()));
    f.close();
    if (!f) throw Error("cannot write '" + path + "' (disk full or no permission?)");
  });
}

void WriteColoredPcd(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                     const FusedCloud& fused) {
  CheckSizes(path, points, fused);
  pcl::PCLPointCloud2 cloud;
  cloud.height = 1;
  cloud.width = static_cast<uint32_t>(points.size());
  cloud.is_dense = false;
  cloud.is_bigendian = false;
  auto add_field = [&](const std::string& name, uint32_t offset, uint8_t datatype) {
    pcl::PCLPointField field;
    field.name = name;
    field.offset = offset;
    field.datatype = datatype;
    field.count = 1;
    cloud.fields.push_back(field);
  };
  add_field("x", 0, pcl::PCLPointField::FLOAT32);
  add_field("y", 4, pcl::PCLPointField::FLOAT32);
  add_field("z", 8, pcl::PCLPointField::FLOAT32);
  add_field("rgb", 12, pcl::PCLPointField::FLOAT32);
  add_field("visible", 16, pcl::PCLPointField::UINT8);
  cloud.point_step = 17;
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.data.assign(static_cast<size_t>(cloud.row_step), 0);
  for (size_t i = 0; i < points.size(); ++i) {
    uint8_t* r = cloud.data.data() + i * cloud.point_step;
    for (int k = 0; k < 3; ++k) {
      const float value = static_cast<float>(points[i][k]);
      std::memcpy(r + 4 * k, &value, 4);
    }
    // PCL's packed colour: 0x00RRGGBB in the bits of a float.
    const uint32_t rgb = (static_cast<uint32_t>(fused.rgb[i][0]) << 16) |
                         (static_cast<uint32_t>(fused.rgb[i][1]) << 8) |
                         static_cast<uint32_t>(fused.rgb[i][2]);
    std::memcpy(r + 12, &rgb, 4);
    r[16] = fused.visible[i] ? 1 : 0;
  }
  WriteFileAtomically(path, [&](const std::string& tmp) {
    pcl::PCDWriter writer;
    if (writer.writeBinary(tmp, cloud) != 0) {
      throw Error("cannot write '" + path + "' (disk full or no permission?)");
    }
  });
}

}  // namespace regcal
