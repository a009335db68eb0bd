# reconstruction: stage 5 (paper §2.7), weighted restricted power diagram on a second Poisson surface.
primrecon_module(reconstruction SOURCES edge_flips.cpp power_weights.cpp reconstruction.cpp
  DEPS primrecon::core primrecon::spatial primrecon::poisson primrecon::rpd)
