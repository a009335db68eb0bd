// Internal: builds a library part into the current gmsh model (needs an open GmshSession).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "synth/synth.hpp"

namespace primrecon::synth {

// Missing values take the part's defaults. UsageError for an unknown part or parameter.
void build_part(const std::string& name, const std::map<std::string, double>& values);

}  // namespace primrecon::synth
