# io: point cloud / mesh / curve readers and atomic writers (PLY, XYZ, OFF, OBJ, STL).
primrecon_module(io
  SOURCES io.cpp atomic_file.cpp ply_read.cpp xyz_read.cpp off_read.cpp obj_read.cpp stl_read.cpp write.cpp
  DEPS primrecon::core)
