// brachio-report: builds report/index.md and report/index.html from the notebooks' sources
// (their `//!` text) and what their runs recorded (`<id>.json` beside the figures).
//
//   brachio-report --out DIR [--docs DIR] NOTEBOOK.cc ...
//
// A notebook's id is its file's stem. Placeholders in the text: {{key}} (a number with its unit,
// or words), {{key:bare}} (the number alone), {{table:key}}, {{figure:key}}. A placeholder the run
// did not record is an error, and nothing is written: the report never shows a number that no
// run produced. --docs copies the figures marked as headline figures into DIR (README images).
// index.html is index.md rendered as CommonMark with GFM tables (markdown_html.cc, libcmark-gfm).
#include <fmt/format.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "markdown_html.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Bad input to the report (a missing record, a placeholder no run recorded): exit 2.
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Failure(path.string() + ": cannot read it");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The `//!` lines of a source, as Markdown: a run of them is one stretch of text; code between
// two runs separates them by a blank line.
std::string Prose(const std::string& source) {
  std::istringstream in(source);
  std::string line, out;
  bool in_prose = false;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, 3, "//!") == 0) {
      std::string text = line.substr(first + 3);
      if (!text.empty() && text[0] == ' ') text.erase(0, 1);
      if (!in_prose && !out.empty()) out += "\n";
      out += text + "\n";
      in_prose = true;
    } else {
      in_prose = false;
    }
  }
  return out;
}

// Recorded text (a number with its unit, words, a caption) is text, not Markdown: each character
// CommonMark could read as inline markup is escaped with a backslash, so Ē* stays a star and a
// recorded * or _ never starts emphasis. A `_` between two ASCII letters or digits (K_e) can
// neither open nor close emphasis and is left as it is.
std::string EscapeText(const std::string& text) {
  const auto alnum = [&](std::size_t i) { return i < text.size() && std::isalnum(static_cast<unsigned char>(text[i])); };
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const bool markup = c == '\\' || c == '`' || c == '*' || c == '[' || c == ']' || c == '<' || c == '&' || c == '|' ||
                        (c == '_' && !(i > 0 && alnum(i - 1) && alnum(i + 1)));
    if (markup) out += '\\';
    out += c;
  }
  return out;
}

std::string FigureFile(const json& figure) {
  return figure.contains("png") ? figure.at("png").get<std::string>() : figure.at("gif").get<std::string>();
}

std::string FigureMarkdown(const json& figure) {
  const std::string caption = figure.value("caption", "");
  const std::string text = EscapeText(caption);
  std::string md = fmt::format("![{}]({})\n\n*{}*", text, FigureFile(figure), text);
  if (figure.contains("svg")) md += fmt::format(" ([SVG]({}))", figure.at("svg").get<std::string>());
  return md;
}

// Replaces every {{...}} in `text` from the notebook's record; throws naming what is missing
// (`id` is the notebook's source file, for the message).
std::string Fill(std::string text, const json& record, const std::string& id) {
  for (int pass = 0; pass < 4; ++pass) {
    std::string out;
    bool changed = false;
    std::size_t at = 0;
    for (std::size_t open = text.find("{{"); open != std::string::npos; open = text.find("{{", at)) {
      const std::size_t close = text.find("}}", open);
      if (close == std::string::npos) throw Failure(id + ": text: an unclosed {{");
      out += text.substr(at, open - at);
      const std::string key = text.substr(open + 2, close - open - 2);
      std::string value;
      if (key.rfind("table:", 0) == 0) {
        const std::string name = key.substr(6);
        if (!record.at("tables").contains(name)) throw Failure(id + ": {{" + key + "}}: the run recorded no such table");
        value = record.at("tables").at(name).get<std::string>();
      } else if (key.rfind("figure:", 0) == 0) {
        const std::string name = key.substr(7);
        if (!record.at("figures").contains(name)) throw Failure(id + ": {{" + key + "}}: the run recorded no such figure");
        value = FigureMarkdown(record.at("figures").at(name));
      } else {
        const bool bare = key.size() > 5 && key.compare(key.size() - 5, 5, ":bare") == 0;
        const std::string name = bare ? key.substr(0, key.size() - 5) : key;
        if (!record.at("numbers").contains(name)) throw Failure(id + ": {{" + key + "}}: the run recorded no such number");
        value = EscapeText(record.at("numbers").at(name).at(bare ? "bare" : "text").get<std::string>());
      }
      out += value;
      changed = true;
      at = close + 2;
    }
    out += text.substr(at);
    text = out;
    if (!changed) return text;
  }
  if (text.find("{{") != std::string::npos) throw Failure(id + ": text: placeholders nested more than 4 deep");
  return text;
}

// The page: the rendered Markdown in a self-contained HTML file (inline style, no downloads). A
// figure shows its SVG where the notebook drew one beside the PNG.
std::string Html(const std::string& markdown, const fs::path& out_dir) {
  const std::string body = brachio::report::MarkdownToHtml(markdown, [&](const std::string& src) {
    if (src.size() > 4 && src.compare(src.size() - 4, 4, ".png") == 0) {
      const std::string svg = src.substr(0, src.size() - 4) + ".svg";
      if (fs::exists(out_dir / svg)) return svg;
    }
    return src;
  });
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<title>brachio: results report</title>\n<style>\n"
         "body{font-family:sans-serif;max-width:62em;margin:2em auto;padding:0 1em;line-height:1.5;color:#222}\n"
         "img{max-width:100%;height:auto}figure{margin:1em 0}table{border-collapse:collapse;margin:1em 0}\n"
         "th,td{border:1px solid #ccc;padding:.3em .6em;vertical-align:top}th{background:#f3f3f3}\n"
         "code{background:#f5f5f5;padding:0 .2em}pre{background:#f5f5f5;padding:.6em;overflow-x:auto}\n"
         "</style>\n</head>\n<body>\n" +
         body + "</body>\n</html>\n";
}

json ReadRecord(const fs::path& path, const std::string& id) {
  if (!fs::exists(path)) throw Failure(path.string() + ": missing (run the notebook " + id + " first)");
  try {
    return json::parse(ReadText(path));
  } catch (const json::exception& e) {
    throw Failure(path.string() + ": not a notebook record (" + e.what() + ")");
  }
}

int Build(const fs::path& out_dir, const fs::path& docs_dir, const std::vector<fs::path>& sources) {
  std::string sections;
  std::string comparison = "| quantity | brachio | paper | why they differ |\n|---|---|---|---|\n";
  json numbers = json::object();
  std::vector<std::pair<std::string, std::string>> headlines;  // report file → docs name
  bool fast = false;
  for (const fs::path& source : sources) {
    const std::string id = source.stem().string();
    const json record = ReadRecord(out_dir / (id + ".json"), id);
    try {
      fast = fast || record.value("fast", false);
      sections += Fill(Prose(ReadText(source)), record, source.string()) + "\n";
      for (const json& c : record.at("comparisons")) {
        const std::string ours = Fill("{{" + c.at("ours").get<std::string>() + "}}", record, source.string());
        comparison += fmt::format("| {} | {} | {} | {} |\n", c.at("quantity").get<std::string>(), ours,
                                  c.at("paper").get<std::string>(),
                                  Fill(c.at("explanation").get<std::string>(), record, source.string()));
      }
      for (const auto& [key, figure] : record.at("figures").items()) {
        const std::string file = FigureFile(figure);
        if (!fs::exists(out_dir / file)) throw Failure((out_dir / file).string() + ": missing (figure " + key + ")");
        const std::string headline = figure.value("headline", "");
        if (!headline.empty()) headlines.emplace_back(file, headline);
      }
      numbers[id] = record.at("numbers");
    } catch (const json::exception& e) {
      throw Failure((out_dir / (id + ".json")).string() + ": not a notebook record (" + e.what() + ")");
    }
  }
  std::string md = "# brachio: the paper's results, regenerated\n\n";
  md += fmt::format(
      "Written by brachio-report from brachio {} (revision {}){}; `cmake --build build --target report` makes "
      "it. Every number and figure below was computed by the notebooks in `notebooks-cpp/` through the "
      "library; their text is the notebooks' comments. Models: `problems/models/`; conventions: x right, y "
      "up, θ1 from the downward vertical, θ2 relative to link 1.\n\n",
      brachio::Version(), brachio::GitRevision(),
      fast ? ", in **fast mode** (smaller grids and fewer seeds than the full report)" : "");
  md += "## Our numbers beside the paper's\n\n" + comparison + "\n" + sections;

  brachio::io::WriteFileAtomically((out_dir / "index.md").string(), md);
  brachio::io::WriteFileAtomically((out_dir / "index.html").string(), Html(md, out_dir));
  brachio::io::WriteFileAtomically((out_dir / "numbers.json").string(), numbers.dump(2) + "\n");
  std::cout << fmt::format("brachio-report: {} and index.html from {} notebooks\n", (out_dir / "index.md").string(),
                           sources.size());
  if (!docs_dir.empty()) {
    fs::create_directories(docs_dir);
    for (const auto& [file, headline] : headlines) {
      fs::copy_file(out_dir / file, docs_dir / headline, fs::copy_options::overwrite_existing);
      std::cout << fmt::format("  {} -> {}\n", file, (docs_dir / headline).string());
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path out_dir = "report";
  fs::path docs_dir;
  std::vector<fs::path> sources;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (arg == "--docs" && i + 1 < argc) {
      docs_dir = argv[++i];
    } else if (!arg.empty() && arg[0] != '-') {
      sources.emplace_back(arg);
    } else {
      std::fprintf(stderr, "error: brachio-report: %s: unknown argument (expected --out DIR [--docs DIR] NOTEBOOK.cc ...)\n",
                   arg.c_str());
      return 2;
    }
  }
  if (sources.empty()) {
    std::fprintf(stderr, "error: brachio-report: no notebooks given (expected NOTEBOOK.cc ...)\n");
    return 2;
  }
  try {
    return Build(out_dir, docs_dir, sources);
  } catch (const Failure& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: brachio-report: %s\n", e.what());
    return 1;
  }
}
