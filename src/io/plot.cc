#include "brachio/io/plot.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"

namespace brachio::io {

bool GnuplotAvailable() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

std::string TerminalFor(const std::string& output_path, const std::string& flag, int width, int height) {
  const std::string ext = std::filesystem::path(output_path).extension().string();
  if (ext == ".svg") {
    return "set terminal svg size " + std::to_string(width) + "," + std::to_string(height) +
           " dynamic enhanced font 'Helvetica,13' background rgb 'white'";
  }
  if (ext == ".png") {
    return "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
           " enhanced font 'Helvetica,12' background rgb 'white'";
  }
  throw InputError(flag, "", "'" + output_path + "': expected a .svg or .png file name");
}

void RunGnuplot(const std::string& script, const std::string& output_path) {
  if (!GnuplotAvailable()) {
    throw InputError(output_path, "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  const std::string temporary_output = TemporaryPathFor(output_path) + std::filesystem::path(output_path).extension().string();
  std::string text = script;
  for (std::size_t pos = text.find("@OUTPUT@"); pos != std::string::npos; pos = text.find("@OUTPUT@", pos)) {
    text.replace(pos, 8, temporary_output);
  }
  const std::string script_path = TemporaryPathFor(output_path) + ".gp";
  {
    std::ofstream out(script_path);
    out << text;
  }
  const std::string command = "gnuplot '" + script_path + "' 2>&1";
  std::string log;
  FILE* pipe = ::popen(command.c_str(), "r");
  int status = -1;
  if (pipe) {
    char buffer[512];
    while (std::fgets(buffer, sizeof buffer, pipe)) log += buffer;
    status = ::pclose(pipe);
  }
  std::error_code ignored;
  std::filesystem::remove(script_path, ignored);
  if (status != 0 || !std::filesystem::exists(temporary_output)) {
    std::filesystem::remove(temporary_output, ignored);
    while (!log.empty() && (log.back() == '\n' || log.back() == '\r')) log.pop_back();
    const auto last = log.rfind('\n');
    throw InputError(output_path, "", "gnuplot failed: " + (last == std::string::npos ? log : log.substr(last + 1)));
  }
  std::filesystem::rename(temporary_output, output_path);
}

}  // namespace brachio::io
