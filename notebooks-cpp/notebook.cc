#include "notebook.h"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"

namespace brachio::notebook {

Options ParseArguments(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--fast") {
      o.fast = true;
    } else if (arg == "--out" && i + 1 < argc) {
      o.out_dir = argv[++i];
    } else {
      std::fprintf(stderr, "error: %s: %s: unknown argument (expected --out DIR and --fast)\n", argv[0], arg.c_str());
      std::exit(2);
    }
  }
  return o;
}

std::string Fixed(double value, int decimals) { return fmt::format("{:.{}f}", value, decimals); }

Notebook::Notebook(std::string id, const Options& options) : id_(std::move(id)), options_(options) {
  std::filesystem::create_directories(options_.out_dir);
  record_ = {{"id", id_}, {"fast", options_.fast}, {"numbers", nlohmann::json::object()},
             {"tables", nlohmann::json::object()}, {"figures", nlohmann::json::object()},
             {"comparisons", nlohmann::json::array()}};
  std::cout << fmt::format("notebook {}{}\n", id_, options_.fast ? " (fast)" : "");
}

std::string Notebook::Path(const std::string& name) const {
  return (std::filesystem::path(options_.out_dir) / (id_ + "-" + name)).string();
}

double Notebook::Number(const std::string& key, double value, const std::string& unit, int decimals) {
  const std::string bare = Fixed(value, decimals);
  record_["numbers"][key] = {{"value", value}, {"unit", unit}, {"decimals", decimals}, {"bare", bare},
                             {"text", unit.empty() ? bare : bare + " " + unit}};
  return value;
}

void Notebook::Words(const std::string& key, const std::string& text) {
  record_["numbers"][key] = {{"text", text}, {"bare", text}};
}

void Notebook::Table(const std::string& key, const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows) {
  for (const auto& row : rows) {
    for (const std::string& cell : row) {
      if (cell.find('|') != std::string::npos) throw std::invalid_argument("table " + key + ": a cell holds '|'");
    }
  }
  std::string md = "|";
  std::string rule = "|";
  for (const std::string& h : header) {
    md += " " + h + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const auto& row : rows) {
    md += "|";
    for (const std::string& cell : row) md += " " + cell + " |";
    md += "\n";
  }
  record_["tables"][key] = md;
}

std::string Notebook::Data(const std::string& key, const io::Table& table) {
  io::WriteCsv(Path(key + ".csv"), table);
  std::string block = "$" + key + " << EOD\n#";
  for (const std::string& c : table.columns) block += " " + c;
  block += "\n";
  for (const auto& row : table.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) block += (c ? " " : "") + fmt::format("{}", row[c]);
    block += "\n";
  }
  return block + "EOD\n";
}

void Notebook::Figure(const std::string& key, const std::string& caption,
                      const std::function<void(const std::string&)>& draw, const std::string& headline) {
  const std::string svg = Path(key + ".svg");
  const std::string png = Path(key + ".png");
  draw(svg);
  draw(png);
  record_["figures"][key] = {{"svg", std::filesystem::path(svg).filename().string()},
                             {"png", std::filesystem::path(png).filename().string()},
                             {"caption", caption}, {"headline", headline}};
  std::cout << fmt::format("  figure {}\n", png);
}

void Notebook::GnuplotFigure(const std::string& key, const std::string& caption, const std::string& script, int width,
                             int height, const std::string& headline) {
  Figure(
      key, caption,
      [&](const std::string& path) {
        std::string text = script;
        const std::string placeholder = "@TERMINAL@";
        const auto at = text.find(placeholder);
        if (at == std::string::npos) throw InputError(key, "", "a notebook's gnuplot script must start with @TERMINAL@");
        text.replace(at, placeholder.size(), io::TerminalFor(path, key, width, height));
        io::RunGnuplot(text, path);
      },
      headline);
}

void Notebook::Animation(const std::string& key, const std::string& caption,
                         const std::function<void(const std::string&)>& draw, const std::string& headline) {
  const std::string gif = Path(key + ".gif");
  draw(gif);
  record_["figures"][key] = {{"gif", std::filesystem::path(gif).filename().string()},
                             {"caption", caption}, {"headline", headline}};
  std::cout << fmt::format("  animation {}\n", gif);
}

void Notebook::Compare(const std::string& quantity, const std::string& ours_key, const std::string& paper,
                       const std::string& explanation) {
  for (const std::string* field : {&quantity, &ours_key, &paper, &explanation}) {
    if (field->find_first_of("|\n") != std::string::npos) {
      throw std::invalid_argument("comparison " + quantity + ": a field holds '|' or a line break");
    }
  }
  record_["comparisons"].push_back(
      {{"quantity", quantity}, {"ours", ours_key}, {"paper", paper}, {"explanation", explanation}});
}

void Notebook::Finish() {
  if (finished_) return;
  finished_ = true;
  io::WriteFileAtomically((std::filesystem::path(options_.out_dir) / (id_ + ".json")).string(), record_.dump(2) + "\n");
}

int Main(int argc, char** argv, const std::function<void(const Options&)>& body) {
  const Options options = ParseArguments(argc, argv);
  try {
    body(options);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", argv[0], e.what());
    return 1;
  }
}

}  // namespace brachio::notebook
