# spatial: kd-tree (nanoflann) with parallel batch queries; average spacing δ.
primrecon_module(spatial SOURCES kdtree.cpp DEPS primrecon::core)
