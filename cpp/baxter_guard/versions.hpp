#pragma once
// Versions of the libraries the core was compiled against.

#include <map>
#include <string>

namespace baxter_guard {

/// {"baxter_guard", "pcl", "eigen", "kdl"} -> version string, as compiled in.
std::map<std::string, std::string> libraryVersions();

}  // namespace baxter_guard
