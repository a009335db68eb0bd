# denoise: stage 4, denoising and normal optimisation by equation (3.1) (paper §2.6).
primrecon_module(denoise SOURCES denoise.cpp pull.cpp local_fit.cpp DEPS primrecon::core primrecon::spatial primrecon::primitives)
