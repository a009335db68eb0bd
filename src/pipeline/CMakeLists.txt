# pipeline: the five stages chained (paper §2.3); the only module that depends on several stages.
primrecon_module(pipeline SOURCES base_check.cpp base_surface.cpp freeform_smooth.cpp pipeline.cpp projection.cpp report.cpp retriangulate.cpp segment_points.cpp shells.cpp untangle.cpp
  DEPS primrecon::connectivity primrecon::segmentation primrecon::features primrecon::denoise
       primrecon::reconstruction primrecon::eval)
