/// \file bad_input_files.h
/// \brief Builders of small malformed input files for the bad-input table (doc/robustness.md)
/// and the hand-made fuzz seeds: NIfTI-1 headers, MetaImage, INR, VTK, OFF surfaces.
#pragma once

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <map>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace cgal_vasc::test {

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

/// A NIfTI-1 single file (.nii, little-endian, float32 unless told) with the given header fields.
struct Nifti_spec {
  std::vector<int> dims{4, 4, 4};
  std::int16_t datatype = 16; // NIFTI_TYPE_FLOAT32
  std::int16_t bitpix = 32;
  std::int32_t sizeof_hdr = 348;
  float vox_offset = 352;
  std::string magic = std::string("n+1\0", 4);
  std::vector<float> voxels;   ///< empty: zeros for every voxel (capped at 1e6)
  std::size_t keep_bytes = 0;  ///< non-zero: truncate the file to this many bytes
};

inline std::string nifti_bytes(const Nifti_spec& s) {
  std::string h(352, '\0');
  auto put = [&](std::size_t at, const void* p, std::size_t n) { std::memcpy(&h[at], p, n); };
  put(0, &s.sizeof_hdr, 4);
  std::array<std::int16_t, 8> dim{};
  dim.fill(1);
  dim[0] = std::int16_t(s.dims.size());
  for (std::size_t i = 0; i < s.dims.size(); ++i)
    dim[i + 1] = std::int16_t(s.dims[i]);
  put(40, dim.data(), 16);
  put(70, &s.datatype, 2);
  put(72, &s.bitpix, 2);
  const std::array<float, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
  put(76, pixdim.data(), 32);
  put(108, &s.vox_offset, 4);
  const float slope = 1;
  put(112, &slope, 4);
  put(344, s.magic.data(), 4);
  std::string data;
  if (!s.voxels.empty()) {
    data.resize(s.voxels.size() * 4);
    std::memcpy(data.data(), s.voxels.data(), data.size());
  } else {
    std::size_t n = 1;
    for (int d : s.dims)
      n *= std::size_t(d > 0 ? d : 0);
    data.assign(std::min<std::size_t>(n, 1000000) * 4, '\0');
  }
  std::string all = h + data;
  if (s.keep_bytes)
    all.resize(s.keep_bytes);
  return all;
}

/// A MetaImage with local data: the header lines, then `ElementDataFile = LOCAL` and `data`.
inline std::string metaimage_bytes(const std::string& header_lines, const std::string& data) {
  return header_lines + "ElementDataFile = LOCAL\n" + data;
}

/// An INRIMAGE-4 header of 2x2x2 uint8 (256 bytes) followed by the voxels.
inline std::string inr_bytes(const std::string& magic = "#INRIMAGE-4#{") {
  std::string h = magic + "\nXDIM=2\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\n";
  h.append(252 - h.size(), '\n');
  h += "##}\n";
  return h + std::string(8, '\0');
}

/// The regular octahedron |x|+|y|+|z| = s, outward; its faces as index triples.
inline std::vector<std::array<double, 3>> octahedron_points(double s = 1, double dx = 0) {
  return {{s + dx, 0, 0}, {-s + dx, 0, 0}, {dx, s, 0}, {dx, -s, 0}, {dx, 0, s}, {dx, 0, -s}};
}
inline std::vector<std::array<int, 3>> octahedron_faces(int offset = 0) {
  std::vector<std::array<int, 3>> f{{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (auto& t : f)
    for (int& v : t)
      v += offset;
  return f;
}

/// An icosphere: the icosahedron subdivided `levels` times, projected on the sphere of radius r.
inline std::vector<std::array<double, 3>> icosphere_points(int levels, double r);
inline std::vector<std::array<int, 3>> icosphere_faces(int levels);

namespace detail {
inline void icosphere(int levels, std::vector<std::array<double, 3>>& p, std::vector<std::array<int, 3>>& f) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
       {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto m = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end())
        return it->second;
      p.push_back({(p[a][0] + p[b][0]) / 2, (p[a][1] + p[b][1]) / 2, (p[a][2] + p[b][2]) / 2});
      return mid[key] = int(p.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& t3 : f) {
      const int a = m(t3[0], t3[1]), b = m(t3[1], t3[2]), c = m(t3[2], t3[0]);
      g.push_back({t3[0], a, c});
      g.push_back({t3[1], b, a});
      g.push_back({t3[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
}
} // namespace detail

inline std::vector<std::array<double, 3>> icosphere_points(int levels, double r) {
  std::vector<std::array<double, 3>> p;
  std::vector<std::array<int, 3>> f;
  detail::icosphere(levels, p, f);
  for (auto& q : p) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    for (double& x : q)
      x *= r / n;
  }
  return p;
}
inline std::vector<std::array<int, 3>> icosphere_faces(int levels) {
  std::vector<std::array<double, 3>> p;
  std::vector<std::array<int, 3>> f;
  detail::icosphere(levels, p, f);
  return f;
}

inline std::string off_bytes(const std::vector<std::array<double, 3>>& points,
                             const std::vector<std::array<int, 3>>& faces) {
  std::string s = "OFF\n" + std::to_string(points.size()) + " " + std::to_string(faces.size()) + " 0\n";
  char buf[128];
  for (const auto& p : points) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
    s += buf;
  }
  for (const auto& t : faces)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}

} // namespace cgal_vasc::test
