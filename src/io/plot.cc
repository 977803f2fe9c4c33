#include "brachio/io/plot.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

extern char** environ;

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"

namespace brachio::io {

bool GnuplotAvailable() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void CheckFigurePath(const std::string& output_path, const std::string& flag) {
  // The path goes into a gnuplot script between single quotes: refuse what would break out.
  for (const char c : output_path) {
    if (c == '\'' || c == '"' || static_cast<unsigned char>(c) < 0x20) {
      throw InputError(flag, "", "'" + output_path + "': quotes and control characters are not allowed in a figure's path");
    }
  }
}

std::string TerminalFor(const std::string& output_path, const std::string& flag, int width, int height) {
  CheckFigurePath(output_path, flag);
  const std::string ext = std::filesystem::path(output_path).extension().string();
  if (ext == ".svg") {
    return "set terminal svg size " + std::to_string(width) + "," + std::to_string(height) +
           " dynamic enhanced font 'Helvetica,13' background rgb 'white'";
  }
  if (ext == ".png") {
    // A PNG's pixels depend on the font fontconfig picks. 'Helvetica' is whatever a machine
    // aliases to it (DejaVu Sans with fonts-dejavu-core alone, Nimbus Sans once
    // fonts-urw-base35 is installed), so the PNG names DejaVu Sans (fonts-dejavu-core, which
    // scripts/setup installs); it has every non-ASCII glyph the figures' text uses.
    return "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
           " enhanced font 'DejaVu Sans,12' background rgb 'white'";
  }
  throw InputError(flag, "", "'" + output_path + "': expected a .svg or .png file name");
}

void RunGnuplot(const std::string& script, const std::string& output_path) {
  if (!GnuplotAvailable()) {
    throw InputError(output_path, "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  (void)ResolveOutput(output_path);  // a directory or a socket is refused before gnuplot runs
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
  // Run gnuplot directly (no shell), its output captured through a pipe.
  std::string log;
  int status = -1;
  int pipe_fds[2];
  if (::pipe(pipe_fds) == 0) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
    std::string program = "gnuplot";
    std::vector<char*> argv = {program.data(), const_cast<char*>(script_path.c_str()), nullptr};
    pid_t pid = 0;
    const int spawned = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(pipe_fds[1]);
    char buffer[512];
    ssize_t n = 0;
    while ((n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0) log.append(buffer, static_cast<std::size_t>(n));
    ::close(pipe_fds[0]);
    if (spawned == 0 && ::waitpid(pid, &status, 0) < 0) status = -1;
  }
  std::error_code ignored;
  std::filesystem::remove(script_path, ignored);
  if (status != 0 || !std::filesystem::exists(temporary_output)) {
    std::filesystem::remove(temporary_output, ignored);
    while (!log.empty() && (log.back() == '\n' || log.back() == '\r')) log.pop_back();
    const auto last = log.rfind('\n');
    throw InputError(output_path, "", "gnuplot failed: " + (last == std::string::npos ? log : log.substr(last + 1)));
  }
  CommitOutput(temporary_output, output_path);
}

}  // namespace brachio::io
