# spatial: kd-tree (nanoflann) with parallel batch queries; average spacing δ; Morton order.
primrecon_module(spatial SOURCES kdtree.cpp spatial_order.cpp DEPS primrecon::core)
