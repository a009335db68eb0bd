# synth: ground-truth CAD parts (gmsh / OpenCASCADE), sampling, perturbed copies (issue 3).
# gmsh has no CMake package on Debian: libgmsh-dev ships the header and the library only.
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
primrecon_module(synth
  SOURCES synth.cpp parts.cpp brep_truth.cpp sampling.cpp mesh_truth.cpp primitive_recovery.cpp gmsh_session.cpp
          writer.cpp
  DEPS primrecon::core primrecon::primitives primrecon::io
  PRIVATE_DEPS ${GMSH_LIBRARY})
target_include_directories(primrecon_synth SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
