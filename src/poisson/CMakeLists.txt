# poisson: screened Poisson base surface (Open3D underneath, linked privately so that its compile
# definitions and include paths stay inside this module).
find_package(Open3D REQUIRED GLOBAL)  # GLOBAL: static consumers link it via $<LINK_ONLY>
primrecon_module(poisson SOURCES screened_poisson.cpp DEPS primrecon::core PRIVATE_DEPS Open3D::Open3D)
