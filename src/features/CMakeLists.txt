# features: stage 3, sharp feature curves on primitive intersections (paper §2.5, second half).
primrecon_module(features SOURCES intersection.cpp features.cpp DEPS primrecon::core primrecon::spatial primrecon::primitives)
