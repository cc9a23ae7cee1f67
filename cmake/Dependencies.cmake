# Third-party dependencies of the core, all from Debian 12 packages (docs/design.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common kdtree search ml)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)

# Debian's kdl_parserConfig.cmake chains to ament and needs ament_package in the build's Python,
# which an isolated or venv build does not have: locate the library and header directly.
find_library(KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)
add_library(baxter_guard_kdl_parser INTERFACE)
target_include_directories(baxter_guard_kdl_parser SYSTEM INTERFACE ${KDL_PARSER_INCLUDE_DIR})
target_link_libraries(baxter_guard_kdl_parser INTERFACE ${KDL_PARSER_LIBRARY})

# Third-party headers are SYSTEM so that -Werror-clean means clean for our own code only.
add_library(baxter_guard_thirdparty INTERFACE)
target_include_directories(baxter_guard_thirdparty SYSTEM INTERFACE
  ${PCL_INCLUDE_DIRS} ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(baxter_guard_thirdparty INTERFACE
  Eigen3::Eigen ${PCL_LIBRARIES} ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  baxter_guard_kdl_parser)
target_compile_definitions(baxter_guard_thirdparty INTERFACE ${PCL_DEFINITIONS})

# PCL's io component (the OpenNI2 grabber) links VTK: only baxter_guard_io uses it, never the core.
# find_package(PCL COMPONENTS io) is not used: it loads Debian's VTK config, whose VTK::mpi target
# fails generation ("link interface ... MPI::MPI_C") unless C is enabled and MPI found, and then
# links ~35 VTK/Qt libraries into every consumer. libpcl_io.so already carries its own VTK
# dependencies, so the library and the OpenNI2 headers are located directly (as for kdl_parser).
find_library(PCL_IO_LIBRARY NAMES pcl_io HINTS ${PCL_LIBRARY_DIRS} REQUIRED)
find_library(OPENNI2_LIBRARY NAMES OpenNI2 REQUIRED)
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2 REQUIRED)
# libfreenect (Kinect v1 on USB). Debian's libfreenect-bin puts a drop-in replacement, fakenect,
# in <libdir>/fakenect/: the same soname, so one build runs on a device or on a recorded dump.
find_library(FREENECT_LIBRARY NAMES freenect REQUIRED)
find_path(FREENECT_INCLUDE_DIR libfreenect.h PATH_SUFFIXES libfreenect REQUIRED)
add_library(baxter_guard_thirdparty_io INTERFACE)
target_include_directories(baxter_guard_thirdparty_io SYSTEM INTERFACE ${OPENNI2_INCLUDE_DIR} ${FREENECT_INCLUDE_DIR})
target_link_libraries(baxter_guard_thirdparty_io INTERFACE
  baxter_guard_thirdparty ${PCL_IO_LIBRARY} ${OPENNI2_LIBRARY} ${FREENECT_LIBRARY})
