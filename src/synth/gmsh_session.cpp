// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/gmsh_session.hpp"

#include <gmsh.h>

namespace primrecon::synth {

namespace {
std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

GmshSession::GmshSession() : lock_(gmsh_mutex()) {
  gmsh_guard("gmsh initialisation", [] {
    // readConfigFiles = false: a user's ~/.gmshrc must not change the ground truth.
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.Verbosity", 0);
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads2D", 1);
    gmsh::model::add("primrecon");
  });
}

GmshSession::~GmshSession() {
  try {
    gmsh::finalize();
  } catch (...) {  // nothing sensible to do while unwinding
  }
}

}  // namespace primrecon::synth
