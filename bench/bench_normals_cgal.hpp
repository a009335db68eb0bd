// CGAL's normal estimation and orientation, wrapped without CGAL types in the interface.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <vector>

namespace primrecon::bench {

// CGAL::mst_orient_normals with k neighbours, from CGAL::pca_estimate_normals (k neighbours)
// when `unoriented` is null, else from the given normals. Returns the normals in input order;
// `not_oriented` receives how many CGAL left unoriented.
std::vector<Vec3> cgal_normals(const std::vector<Vec3>& points, const std::vector<Vec3>* unoriented, int k,
                               std::size_t* not_oriented = nullptr);

}  // namespace primrecon::bench
