# connectivity: stage 1 (paper §2.4): PCA normals and their orientation, then the point graph
# (dual of the restricted Voronoi diagram of the points on the screened Poisson base surface).
primrecon_module(connectivity SOURCES normals.cpp sign_rules.cpp noise_scale.cpp wedge.cpp edge_planes.cpp visibility.cpp sheet_edges.cpp connectivity.cpp
  DEPS primrecon::core primrecon::spatial primrecon::poisson primrecon::rpd)
