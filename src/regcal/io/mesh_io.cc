// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// PLY meshes are read by a small reader of our own (internal::PlyBodyReader,
// shared with the cloud reader) rather than through
// pcl::io::loadPLYFile(pcl::PolygonMesh): PCL copies face indices without
// checking them against the vertex count, accepts lists of any length without
// telling us which face was bad, and goes through a PCLPointCloud2 copy of the
// vertices. Here every face is checked (range, at least 3 vertices) with a
// message naming the face, polygons are fan-triangulated, and the header has
// already been checked against the file size before anything is allocated.
#include "regcal/io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"
#include "regcal/io/ply_header.h"

namespace regcal {

using internal::PlyBodyReader;
using internal::PlyElement;
using internal::PlyFormat;
using internal::PlyHeader;
using internal::PlyProperty;
using internal::PlyType;

TriangleMesh ReadPlyMesh(const std::string& path) {
  const PlyHeader header = internal::ReadPlyHeader(path);
  internal::CheckPlyBodySize(header, path);
  const PlyElement* vertex_element = header.Find("vertex");
  if (vertex_element == nullptr || vertex_element->count == 0) {
    throw Error("PLY file '" + path + "' has no vertices; give a mesh with vertices and faces");
  }
  const PlyElement* face_element = header.Find("face");
  if (face_element == nullptr || face_element->count == 0) {
    throw Error("PLY file '" + path + "' has no faces; give a triangle mesh, or give the region " +
                "as a point cloud (without faces) so that it is meshed");
  }
  int coordinate[3];
  for (int k = 0; k < 3; ++k) {
    const char* name = k == 0 ? "x" : (k == 1 ? "y" : "z");
    coordinate[k] = vertex_element->FindProperty(name);
    if (coordinate[k] < 0 || vertex_element->properties[coordinate[k]].is_list) {
      throw Error("PLY file '" + path + "': the vertex element has no scalar property '" + name +
                  "'");
    }
  }
  int indices_property = face_element->FindProperty("vertex_indices");
  if (indices_property < 0) indices_property = face_element->FindProperty("vertex_index");
  if (indices_property < 0 || !face_element->properties[indices_property].is_list) {
    throw Error("PLY file '" + path + "': the face element has no list property " +
                "'vertex_indices' (or 'vertex_index')");
  }
  if (vertex_element->count > static_cast<uint64_t>(std::numeric_limits<int>::max())) {
    throw Error("PLY file '" + path + "' has more vertices than regcal can index");
  }

  const std::string bytes = ReadFileBytes(path, "PLY file");
  PlyBodyReader reader(bytes, header, path);
  TriangleMesh mesh;
  mesh.vertices.reserve(vertex_element->count);
  std::vector<double> values;
  std::vector<double> polygon;
  for (const PlyElement& element : header.elements) {
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    for (uint64_t record = 0; record < element.count; ++record) {
      reader.SetContext(element.name, record);
      values.assign(element.properties.size(), 0.0);
      for (size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (!property.is_list) {
          values[p] = reader.Read(property.type);
          continue;
        }
        const uint64_t length = reader.ReadListLength(property);
        const bool keep = is_face && static_cast<int>(p) == indices_property;
        if (keep) polygon.clear();
        for (uint64_t i = 0; i < length; ++i) {
          const double item = reader.Read(property.type);
          if (keep) polygon.push_back(item);
        }
      }
      if (is_vertex) {
        const Eigen::Vector3d v(values[coordinate[0]], values[coordinate[1]],
                                values[coordinate[2]]);
        if (!v.allFinite()) reader.Fail("has a non-finite coordinate (NaN or infinity)");
        mesh.vertices.push_back(v);
      } else if (is_face) {
        if (polygon.size() < 3) {
          reader.Fail("has " + std::to_string(polygon.size()) +
                      " vertex indices; a face needs at least 3");
        }
        for (const double index : polygon) {
          // Written so that NaN fails too (a float-typed index list).
          if (!(index >= 0.0 && index < static_cast<double>(vertex_element->count))) {
            std::ostringstream s;
            s << "refers to vertex " << std::fixed << std::setprecision(0) << index
              << " but the file has " << vertex_element->count << " vertices";
            if (vertex_element->count > 0) s << " (0.." << vertex_element->count - 1 << ")";
            s << "; fix the face list";
            reader.Fail(s.str());
          }
          if (index != std::floor(index)) {
            std::ostringstream s;
            s << "refers to vertex " << index << ", not a whole number; fix the face list";
            reader.Fail(s.str());
          }
        }
        // Fan triangulation of polygons with more than 3 corners.
        for (size_t k = 1; k + 1 < polygon.size(); ++k) {
          mesh.faces.emplace_back(static_cast<int>(polygon[0]), static_cast<int>(polygon[k]),
                                  static_cast<int>(polygon[k + 1]));
        }
      }
    }
  }
  return mesh;
}

bool PlyHasFaces(const std::string& path) {
  RequireReadableFile(path, "PLY file");
  std::ifstream in(path, std::ios::binary);
  char prefix[5] = {0, 0, 0, 0, 0};
  in.read(prefix, 5);
  if (!internal::LooksLikePly(std::string(prefix, static_cast<size_t>(in.gcount())))) {
    return false;
  }
  const PlyHeader header = internal::ReadPlyHeader(path);
  const PlyElement* face = header.Find("face");
  return face != nullptr && face->count > 0;
}

void WritePlyMesh(const std::string& path, const TriangleMesh& mesh) {
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw Error("cannot write mesh '" + path + "': vertex " + std::to_string(i) +
                  " is not finite");
    }
  }
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.faces[f][k] < 0 || mesh.faces[f][k] >= n) {
        throw Error("cannot write mesh '" + path + "': face " + std::to_string(f) +
                    " refers to vertex " + std::to_string(mesh.faces[f][k]) + " of " +
                    std::to_string(n));
      }
    }
  }
  std::ostringstream head;
  head << "ply\nformat binary_little_endian 1.0\ncomment written by regcal\n"
       << "element vertex " << mesh.vertices.size() << "\n"
       << "property double x\nproperty double y\nproperty double z\n"
       << "element face " << mesh.faces.size() << "\n"
       << "property list uchar int vertex_indices\nend_header\n";
  std::string bytes = head.str();
  bytes.reserve(bytes.size() + mesh.vertices.size() * 24 + mesh.faces.size() * 13);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) internal::AppendLittleEndian<double>(v[k], &bytes);
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    internal::AppendLittleEndian<uint8_t>(3, &bytes);
    for (int k = 0; k < 3; ++k) internal::AppendLittleEndian<int32_t>(f[k], &bytes);
  }
  WriteTextFileAtomically(path, bytes);
}

}  // namespace regcal
