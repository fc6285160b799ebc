#pragma once
/// \file
/// The point-cloud value type (§V-A1 of the paper: the surface as the camera sees it).
///
/// Positions are stored column-wise, a 3 × n matrix, so one point is contiguous in memory
/// (what the kd-tree and every per-point kernel read). Colours, normals and per-point
/// scalar fields are optional: an optional attribute is either empty (zero columns/rows)
/// or has exactly one entry per point. `validate()` checks that invariant.
///
/// \code
/// tec::PointCloudd cloud = tec::read_ply("scan.ply");
/// for (tec::Index i = 0; i < cloud.size(); ++i) use(cloud.point(i));
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace tec {

/// A named per-point scalar field (heat, coverage, target, confidence, …).
template <RealScalar Scalar>
struct ScalarField {
  std::string name;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> values;
};

/// A coloured point cloud with optional normals and named per-point fields.
template <RealScalar Scalar_>
struct PointCloud {
  using Scalar = Scalar_;
  using Positions = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;
  using Colors = Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic>;
  using Alphas = Eigen::Matrix<std::uint8_t, 1, Eigen::Dynamic>;
  using Field = ScalarField<Scalar>;

  Positions positions;  ///< 3 × n, metres by convention.
  Colors colors;        ///< empty, or 3 × n RGB in 0..255.
  Alphas alphas;        ///< empty, or 1 × n (only when the source had an alpha channel).
  Positions normals;    ///< empty, or 3 × n unit normals.
  std::vector<Field> fields;  ///< each of size n.

  [[nodiscard]] Index size() const noexcept { return positions.cols(); }
  [[nodiscard]] bool empty() const noexcept { return positions.cols() == 0; }
  [[nodiscard]] bool has_colors() const noexcept { return colors.cols() != 0; }
  [[nodiscard]] bool has_alphas() const noexcept { return alphas.cols() != 0; }
  [[nodiscard]] bool has_normals() const noexcept { return normals.cols() != 0; }

  [[nodiscard]] auto point(Index i) const { return positions.col(i); }
  [[nodiscard]] auto point(Index i) { return positions.col(i); }

  /// The field called `name`, or nullptr.
  [[nodiscard]] const Field* field(const std::string& field_name) const noexcept {
    for (const auto& f : fields)
      if (f.name == field_name) return &f;
    return nullptr;
  }

  /// Adds (or replaces) the field `name`. Throws InvalidArgument on a size mismatch.
  void set_field(std::string field_name, Eigen::Matrix<Scalar, Eigen::Dynamic, 1> values) {
    if (values.size() != size())
      throw InvalidArgument("PointCloud::set_field: field '" + field_name + "' has " +
                            std::to_string(values.size()) + " values for " +
                            std::to_string(size()) + " points");
    for (auto& f : fields)
      if (f.name == field_name) {
        f.values = std::move(values);
        return;
      }
    fields.push_back(Field{std::move(field_name), std::move(values)});
  }

  /// Throws InvalidArgument if an optional attribute is neither empty nor of size n.
  void validate() const {
    auto check = [&](Index count, const char* what) {
      if (count != 0 && count != size())
        throw InvalidArgument(std::string("PointCloud: ") + what + " has " +
                              std::to_string(count) + " entries for " +
                              std::to_string(size()) + " points");
    };
    check(colors.cols(), "colors");
    check(alphas.cols(), "alphas");
    check(normals.cols(), "normals");
    for (const auto& f : fields) check(f.values.size(), ("field '" + f.name + "'").c_str());
  }

  /// The cloud restricted to the points `indices` (in that order), every attribute kept.
  [[nodiscard]] PointCloud select(const std::vector<Index>& indices) const {
    PointCloud out;
    const auto m = static_cast<Index>(indices.size());
    out.positions.resize(3, m);
    if (has_colors()) out.colors.resize(3, m);
    if (has_alphas()) out.alphas.resize(1, m);
    if (has_normals()) out.normals.resize(3, m);
    out.fields.reserve(fields.size());
    for (const auto& f : fields) out.fields.push_back(Field{f.name, decltype(f.values)(m)});
    for (Index k = 0; k < m; ++k) {
      const Index i = indices[static_cast<std::size_t>(k)];
      out.positions.col(k) = positions.col(i);
      if (has_colors()) out.colors.col(k) = colors.col(i);
      if (has_alphas()) out.alphas(k) = alphas(i);
      if (has_normals()) out.normals.col(k) = normals.col(i);
      for (std::size_t f = 0; f < fields.size(); ++f) out.fields[f].values(k) = fields[f].values(i);
    }
    return out;
  }
};

using PointCloudf = PointCloud<float>;
using PointCloudd = PointCloud<double>;

}  // namespace tec
