# The only pybind11 code: the private extension module baxter_guard._core.
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  module.cpp
  bind_kinematics.cpp
  bind_io.cpp
  bind_perception.cpp
)
target_link_libraries(_core PRIVATE baxter_guard_core baxter_guard_io)
target_link_libraries(_core PRIVATE baxter_guard_warnings)
install(TARGETS _core LIBRARY DESTINATION baxter_guard COMPONENT python)
