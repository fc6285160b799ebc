#pragma once
/// \file
/// A triangle mesh as plain arrays: vertices 3 × n (column per vertex), faces 3 × m
/// (column per triangle, vertex indices). No connectivity structure: algorithms that need
/// one build it themselves. Non-manifold and inconsistently oriented meshes are allowed.

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace tec {

template <RealScalar Scalar_>
struct TriangleMesh {
  using Scalar = Scalar_;
  using Vertices = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;
  using Faces = Eigen::Matrix<std::int32_t, 3, Eigen::Dynamic>;

  Vertices vertices;  ///< 3 × n
  Faces faces;        ///< 3 × m, indices into vertices

  [[nodiscard]] Index vertex_count() const noexcept { return vertices.cols(); }
  [[nodiscard]] Index face_count() const noexcept { return faces.cols(); }

  /// Throws InvalidArgument if a face index is out of range.
  void validate() const {
    for (Index f = 0; f < faces.cols(); ++f)
      for (int c = 0; c < 3; ++c)
        if (faces(c, f) < 0 || faces(c, f) >= vertices.cols())
          throw InvalidArgument("TriangleMesh: face " + std::to_string(f) + " refers to vertex " +
                                std::to_string(faces(c, f)) + " of " +
                                std::to_string(vertices.cols()));
  }
};

using TriangleMeshf = TriangleMesh<float>;
using TriangleMeshd = TriangleMesh<double>;

}  // namespace tec
