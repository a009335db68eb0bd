# rpd: restricted power diagram (and Voronoi, equal weights) of seeds on a triangle mesh, its dual
# restricted Delaunay triangulation and the repair of that dual. CGAL (AABB tree, exact numbers)
# stays inside the .cpp files.
find_package(CGAL REQUIRED)
primrecon_module(rpd
  SOURCES restricted_power_diagram.cpp power_predicates.cpp cell_clipper.cpp projection.cpp dual_repair.cpp hole_fill.cpp
          cells_obj.cpp
  DEPS primrecon::core primrecon::spatial
  PRIVATE_DEPS primrecon::eval CGAL::CGAL)
