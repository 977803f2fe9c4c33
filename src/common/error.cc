#include "brachio/common/error.h"

#include <fmt/format.h>

namespace brachio {
namespace {
std::string Compose(const std::string& source, const std::string& field, const std::string& message) {
  std::string out;
  if (!source.empty()) out += source + ": ";
  if (!field.empty()) out += field + ": ";
  return out + message;
}
}  // namespace

InputError::InputError(std::string source, std::string field, std::string message)
    : std::runtime_error(Compose(source, field, message)),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)) {}

std::string InputError::text() const { return Compose(source_, field_, message_); }

std::string FormatNumber(double value) { return fmt::format("{:.6g}", value); }

}  // namespace brachio
