#pragma once
// The operator console's files (web/), compiled into the program by CMake
// (src/api/embed_files.cmake): the console ships with the binary and needs
// nothing from elsewhere at run time.

#include <string_view>
#include <vector>

namespace mecanum::api {

struct ConsoleAsset {
  std::string_view path;  ///< URL path, "/index.html"
  std::string_view content_type;
  std::string_view body;
};

const std::vector<ConsoleAsset>& console_assets();

}  // namespace mecanum::api
