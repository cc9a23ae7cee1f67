# The core library: PCL, Eigen, KDL, urdfdom. No pybind11, no Python.
add_library(baxter_guard_core STATIC
  baselines/pcl_kmeans.cpp
  baselines/pcl_roi.cpp
  kinematics/robot_model.cpp
  kinematics/skeleton.cpp
  perception/classify.cpp
  perception/cloud.cpp
  perception/collision.cpp
  perception/config.cpp
  perception/kmeans.cpp
  perception/pipeline.cpp
  perception/roi.cpp
  perception/sphere_model.cpp
  versions.cpp
)
target_include_directories(baxter_guard_core PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(baxter_guard_core PUBLIC baxter_guard_thirdparty)
target_compile_options(baxter_guard_core PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Werror)
