#include "baxter_guard/versions.hpp"

#include <Eigen/Core>
#include <kdl/config.h>
#include <pcl/pcl_config.h>

namespace baxter_guard {

std::map<std::string, std::string> libraryVersions() {
  return {
      {"pcl", PCL_VERSION_PRETTY},
      {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                    std::to_string(EIGEN_MINOR_VERSION)},
      {"kdl", KDL_VERSION_STRING},
  };
}

}  // namespace baxter_guard
