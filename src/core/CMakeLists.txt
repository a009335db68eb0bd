# core: types, errors, logging and progress (Context), parameters, randomness, normalisation.
primrecon_module(core
  SOURCES types.cpp context.cpp random.cpp params.cpp normalize.cpp mesh_topology.cpp surface_sampling.cpp memory.cpp
  DEPS Eigen3::Eigen TBB::tbb fmt::fmt nlohmann_json::nlohmann_json)
