# primitives: the four primitive types, their distances, projections and fitting (paper §2.5).
primrecon_module(primitives SOURCES primitive.cpp fit.cpp DEPS primrecon::core)
