#pragma once
/// @file Errors for bad user input.
///
/// Bad input (a wrong file, a missing field, an unphysical number) is an InputError naming the
/// source (file path, preset or command-line flag), the field and what was expected. The CLI
/// prints it as one line, `error: <source>: <field>: <message>`, and exits with status 2.
/// Numerical failure is never an exception: solvers and simulators return a status.

#include <stdexcept>
#include <string>

namespace brachio {

class InputError : public std::runtime_error {
 public:
  /// @param source file path, preset name or flag ("--omega"); may be empty.
  /// @param field  the offending field ("m1", "parameters.lc2"); may be empty.
  /// @param message what is wrong and what was expected.
  InputError(std::string source, std::string field, std::string message);

  const std::string& source() const noexcept { return source_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& message() const noexcept { return message_; }
  /// "source: field: message" as one string, bytes kept (what() stops at a NUL byte).
  std::string text() const;

 private:
  std::string source_;
  std::string field_;
  std::string message_;
};

/// Formats a number for messages with up to 6 significant digits ("0.5", "3.499", "1e-09").
std::string FormatNumber(double value);

}  // namespace brachio
