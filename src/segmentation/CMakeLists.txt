# segmentation: stage 2 (paper §2.5), the genetic algorithm over segmentations of the point graph.
primrecon_module(segmentation
  SOURCES graph.cpp standin.cpp chromosome.cpp coaxial.cpp init.cpp operators.cpp refine.cpp rings.cpp creases.cpp corners.cpp rims.cpp rim_squaring.cpp walls.cpp detect.cpp
  DEPS primrecon::primitives primrecon::spatial primrecon::core)
