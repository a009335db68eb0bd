# eval: the paper's metrics (§3.1) and mesh validity; CGAL AABB trees for exact distances.
find_package(CGAL REQUIRED)
primrecon_module(eval
  SOURCES surface_distance.cpp self_intersections.cpp sampling.cpp mesh_metrics.cpp mesh_validity.cpp
          point_metrics.cpp hungarian.cpp primitives_json.cpp segmentation_metrics.cpp eval_json.cpp
  DEPS primrecon::core primrecon::spatial primrecon::primitives nlohmann_json::nlohmann_json
  PRIVATE_DEPS CGAL::CGAL)
