#include "cli_util.h"

#include <filesystem>

#include "brachio/common/error.h"
#include "brachio/model/model_io.h"

namespace brachio::cli {

model::RobotModel LoadModelFor(const std::string& flag, const std::string& name_or_path) {
  try {
    return model::LoadModel(name_or_path);
  } catch (const InputError& e) {
    if (e.source() == name_or_path && e.field() == "model") {
      throw InputError(flag, name_or_path, e.message());
    }
    throw;
  }
}

void RequireOutputDirectory(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw InputError(flag, "", "'" + path + "': the directory '" + parent.string() + "' does not exist");
  }
}

}  // namespace brachio::cli
