#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include "cli_util.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <filesystem>

#include "brachio/common/error.h"
#include "brachio/common/suggest.h"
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

namespace {

// The flag's long name ("-o,--output" → "--output"), as errors name it.
std::string LongName(const std::string& names) {
  const auto comma = names.rfind(',');
  return comma == std::string::npos ? names : names.substr(comma + 1);
}

// Upper-case dimension for the help ("a length" → "LENGTH").
std::string DimensionWord(Unit unit) {
  std::string word = UnitExpectation(unit);
  word = word.substr(word.find(' ') + 1);
  word = word.substr(0, word.find(':'));
  for (char& c : word) c = c == ' ' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return word;
}

}  // namespace

std::string QuantityTypeName(Unit unit) {
  if (unit == Unit::kDimensionless) return "FLOAT";
  return fmt::format("{} [{}]", DimensionWord(unit), UnitName(unit));
}

namespace {

// The option `name` whose value the quantity parser reads into `target` (a double or an
// optional one), errors naming the flag.
template <class Target>
CLI::Option* AddParsedQuantity(CLI::App* cmd, const std::string& name, Target& target, Unit unit,
                               const std::string& description) {
  const std::string flag = LongName(name);
  CLI::Option* o = cmd->add_option_function<std::string>(
      name, [&target, unit, flag](const std::string& text) { target = ParseQuantity(text, unit, flag, "", BareNumber::kAllowed); },
      description);
  return o->type_name(QuantityTypeName(unit));
}

}  // namespace

CLI::Option* AddQuantityOption(CLI::App* cmd, const std::string& name, double& target, Unit unit,
                               const std::string& description) {
  return AddParsedQuantity(cmd, name, target, unit, description)->default_str(FormatNumber(target));
}

CLI::Option* AddQuantityOption(CLI::App* cmd, const std::string& name, std::optional<double>& target, Unit unit,
                               const std::string& description) {
  return AddParsedQuantity(cmd, name, target, unit, description);
}

std::vector<double> ParseQuantityList(const std::string& text, char separator, const std::string& flag,
                                      const std::vector<Unit>& units, const std::string& expected) {
  std::vector<double> values;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(separator, begin), text.size());
    const Unit unit = units.empty() ? Unit::kDimensionless : units[std::min(values.size(), units.size() - 1)];
    try {
      values.push_back(ParseQuantity(std::string_view(text).substr(begin, end - begin), unit, flag, "", BareNumber::kAllowed));
    } catch (const InputError& e) {
      // A unit of the wrong dimension is said as such; any other fault as the list's form.
      if (e.message().rfind("unit '", 0) == 0) throw;
      throw InputError(flag, "", fmt::format("'{}': expected {}", text, expected));
    }
    begin = end + 1;
  }
  return values;
}

std::vector<double> ParseNumberList(const std::string& text, char separator, const std::string& flag,
                                    const std::string& expected) {
  return ParseQuantityList(text, separator, flag, {Unit::kDimensionless}, expected);
}

std::vector<double> ParseGrid(const std::string& text, const std::string& flag, int max_count, Unit unit) {
  const std::string expected = fmt::format("A:B:N with A < B and an integer 2 <= N <= {}", max_count);
  const std::vector<double> parts = ParseQuantityList(text, ':', flag, {unit, unit, Unit::kDimensionless}, expected);
  if (parts.size() != 3 || !(parts[1] > parts[0]) || parts[2] < 2 || parts[2] > max_count ||
      parts[2] != std::floor(parts[2])) {
    throw InputError(flag, "", fmt::format("'{}': expected {}", text, expected));
  }
  const int n = static_cast<int>(parts[2]);
  std::vector<double> grid;
  for (int i = 0; i < n; ++i) grid.push_back(parts[0] + (parts[1] - parts[0]) * i / (n - 1));
  return grid;
}

namespace {

// The option called `name` on the command line's subcommands (deepest first), or nullptr.
const CLI::Option* FindOption(const CLI::App& app, const std::string& name) {
  for (const CLI::App* sub : app.get_subcommands()) {
    if (const CLI::Option* o = FindOption(*sub, name)) return o;
  }
  return app.get_option_no_throw(name);
}

// The subcommand the command line chose (the deepest), or the app itself.
const CLI::App& ChosenCommand(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) return ChosenCommand(*sub);
  return app;
}

// Every spelling of the options of `command` ("--tolerance", "-o", "--output").
std::vector<std::string> OptionNames(const CLI::App& command) {
  std::vector<std::string> names;
  for (const CLI::Option* o : command.get_options()) {
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  }
  return names;
}

// Whether `arg` is written as an option ("--x", "-x"; not a negative number).
bool LooksLikeOption(const std::string& arg) {
  return arg.size() >= 2 && arg[0] == '-' && !(arg[1] >= '0' && arg[1] <= '9') && arg[1] != '.';
}

// Whether the command line holds an option no command knows.
bool HasUnknownOption(const CLI::App& app) {
  for (const std::string& arg : app.remaining(true)) {
    if (LooksLikeOption(arg)) return true;
  }
  return false;
}

// What CLI11 could not place: the first unknown option (before any value it was given), with the
// chosen command's option nearest to it; else the first argument nothing takes.
std::string DescribeExtras(const CLI::App& app) {
  const CLI::App& command = ChosenCommand(app);
  const std::vector<std::string> extras = app.remaining(true);
  for (const std::string& arg : extras) {
    if (!LooksLikeOption(arg)) continue;
    const std::string option = arg.substr(0, arg.find('='));
    return option + ": unknown option" + DidYouMean(option, OptionNames(command)) + " (see --help)";
  }
  const std::string first = extras.empty() ? std::string("?") : extras.front();
  return "'" + first + "': unexpected argument (see --help)";
}

}  // namespace

std::string DescribeParseError(const CLI::App& app, const CLI::ParseError& e) {
  const int code = e.get_exit_code();
  const std::string message = e.what();
  // A misspelt required option ("--spacng 0.6") is reported as what it is, not as the option missing.
  if (code == static_cast<int>(CLI::ExitCodes::RequiredError) && HasUnknownOption(app)) return DescribeExtras(app);
  if (code == static_cast<int>(CLI::ExitCodes::RequiredError)) {
    // "--spacing is required": say what is expected.
    const auto space = message.find(' ');
    const std::string flag = message.substr(0, space);
    if (const CLI::Option* o = FindOption(app, flag)) {
      return flag + ": missing (required: " + o->get_description() + ")";
    }
  }
  if (code == static_cast<int>(CLI::ExitCodes::ExtrasError)) return DescribeExtras(app);
  if (code == static_cast<int>(CLI::ExitCodes::ConversionError)) {
    // "Could not convert: --omega = abc"
    const auto colon = message.find(": ");
    const auto equals = message.find(" = ");
    if (colon != std::string::npos && equals != std::string::npos && equals > colon) {
      const std::string flag = message.substr(colon + 2, equals - colon - 2);
      const CLI::Option* o = FindOption(app, flag);
      const bool integer = o && o->get_type_name().find("INT") != std::string::npos;
      return flag + ": '" + message.substr(equals + 3) + "' is not a valid value (expected " +
             (integer ? "an integer" : "a number") + ")";
    }
  }
  if (code == static_cast<int>(CLI::ExitCodes::ArgumentMismatch)) {
    const auto colon = message.find(": ");
    // "--config: 1 required TEXT missing": the flag came last, without its value.
    if (colon != std::string::npos && message.find(" required ") != std::string::npos &&
        message.size() >= 8 && message.compare(message.size() - 8, 8, " missing") == 0) {
      const CLI::Option* o = FindOption(app, message.substr(0, colon));
      return message.substr(0, colon) + ": its value is missing" +
             (o ? " (expected " + o->get_description() + ")" : std::string());
    }
    if (colon != std::string::npos) return message.substr(0, colon) + ": given more than once or with the wrong number of values";
  }
  return message;
}


void RequireOutputDirectory(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
    const bool exists = std::filesystem::exists(parent, ec);
    throw InputError(flag, "", "'" + path + "': '" + parent.string() +
                                   (exists ? "' is not a directory" : "': the directory does not exist"));
  }
  if (std::filesystem::is_directory(path, ec)) throw InputError(flag, "", "'" + path + "' is a directory (expected a file name)");
}

std::string Printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
    } else {
      out += c;
    }
  }
  return out;
}

InputError FieldFlags::Rename(const InputError& e) const {
  if (e.source() != origin_) return e;
  for (const auto& [field, flag] : map_) {
    const std::string& f = e.field();
    const bool match = f == field || (f.size() > field.size() && f.compare(0, field.size(), field) == 0 &&
                                      (f[field.size()] == '.' || f[field.size()] == '['));
    if (match) return InputError(flag, "", e.message());
  }
  return e;
}

void DrawProgress(long done, long total, const std::string& label, long every) {
  static const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (!tty || (done != total && every > 1 && done % every != 0)) return;
  const long width = 30, filled = total > 0 ? std::min(width, done * width / total) : width;
  std::fprintf(stderr, "\r[%s%s] %ld/%ld %-32s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total, label.c_str());
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace brachio::cli
