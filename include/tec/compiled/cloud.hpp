#pragma once
/// \file
/// tec::compiled's instantiations for <tec/cloud/>: PLY reading, voxel filtering, spacing
/// and the kd-tree (see <tec/compiled/compiled.hpp>).

#include <tec/cloud/filters.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/ply.hpp>

#include <filesystem>
#include <istream>
#include <string>
#include <type_traits>

#define TEC_COMPILED_CLOUD(PREFIX, S)                                                                           \
  PREFIX template ::tec::PointCloud<S> tec::read_ply<S>(std::istream&, const std::string&, ::tec::PlyReadReport*, \
                                                        const ::tec::PlyReadOptions&);                          \
  PREFIX template ::tec::PointCloud<S> tec::read_ply<S>(const std::filesystem::path&, ::tec::PlyReadReport*,     \
                                                        const ::tec::PlyReadOptions&);                          \
  PREFIX template ::tec::PointCloud<S> tec::voxel_grid<S>(const ::tec::PointCloud<S>&, std::type_identity_t<S>);  \
  PREFIX template S tec::point_spacing<S>(const ::tec::KdTree<S>&, ::tec::Index);                              \
  PREFIX template class tec::KdTree<S>;

#if defined(TEC_COMPILED)
TEC_COMPILED_CLOUD(extern, double)
TEC_COMPILED_CLOUD(extern, float)
#endif
