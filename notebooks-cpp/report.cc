// brachio-report: builds report/index.md and report/index.html from the notebooks' sources
// (their `//!` text) and what their runs recorded (`<id>.json` beside the figures).
//
//   brachio-report --out DIR [--docs DIR] NOTEBOOK.cc ...
//
// A notebook's id is its file's stem. Placeholders in the text: {{key}} (a number with its unit,
// or words), {{key:bare}} (the number alone), {{table:key}}, {{figure:key}}. A placeholder the run
// did not record is an error, and nothing is written: the report never shows a number that no
// run produced. --docs copies the figures marked as headline figures into DIR (README images).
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

// Markdown's emphasis markers in recorded text (Ē* in a caption) are escaped.
std::string EscapeEmphasis(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '*' || c == '_' || c == '`') out += '\\';
    out += c;
  }
  return out;
}

std::string FigureFile(const json& figure) {
  return figure.contains("png") ? figure.at("png").get<std::string>() : figure.at("gif").get<std::string>();
}

std::string FigureMarkdown(const json& figure) {
  const std::string caption = figure.value("caption", "");
  std::string md = fmt::format("![{}]({})\n\n*{}*", caption, FigureFile(figure), EscapeEmphasis(caption));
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
        value = record.at("numbers").at(name).at(bare ? "bare" : "text").get<std::string>();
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

// --- A small Markdown → HTML rendering of what the notebooks write ----------------------------
// Headings, paragraphs, "- " lists, pipe tables, images on a line of their own, ``` code, and
// inline `code`, **bold**, *emphasis* and [links](url).

std::string Escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

bool Space(const std::string& s, std::size_t i) { return i >= s.size() || s[i] == ' '; }

// Emphasis opens at a `*` after a space, an opening bracket or the start and before a
// non-space, and closes at a `*` after a non-space and before a space, punctuation or the end
// (so Ē* in the middle of a sentence stays a star). `\x` is a literal x.
bool Opens(const std::string& s, std::size_t i, std::size_t width) {
  const bool after_space = i == 0 || s[i - 1] == ' ' || s[i - 1] == '(' || s[i - 1] == '[';
  return after_space && !Space(s, i + width);
}
std::size_t Closing(const std::string& s, std::size_t from, const std::string& marker) {
  for (std::size_t j = from; j < s.size(); ++j) {
    if (s[j] == '`') {  // code spans hold no emphasis
      const std::size_t end = s.find('`', j + 1);
      if (end == std::string::npos) return std::string::npos;
      j = end;
      continue;
    }
    if (s.compare(j, marker.size(), marker) != 0) continue;
    const std::size_t after = j + marker.size();
    // A run of stars closes only as a whole: `*` does not close on one star of `**`.
    if ((after < s.size() && s[after] == '*') || (j > 0 && s[j - 1] == '*')) {
      while (j + 1 < s.size() && s[j + 1] == '*') ++j;
      continue;
    }
    const bool before_ok = j > 0 && s[j - 1] != ' ' && s[j - 1] != '\\';
    const bool after_ok = after >= s.size() || std::ispunct(static_cast<unsigned char>(s[after])) ||
                          s[after] == ' ' || static_cast<unsigned char>(s[after]) >= 0x80;
    if (before_ok && after_ok) return j;
  }
  return std::string::npos;
}

std::string Inline(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    if (s[i] == '\\' && i + 1 < s.size() && std::ispunct(static_cast<unsigned char>(s[i + 1]))) {
      out += Escape(std::string(1, s[i + 1]));
      i += 2;
      continue;
    }
    if (s[i] == '`') {
      const auto end = s.find('`', i + 1);
      if (end != std::string::npos) {
        out += "<code>" + Escape(s.substr(i + 1, end - i - 1)) + "</code>";
        i = end + 1;
        continue;
      }
    }
    if (s.compare(i, 2, "**") == 0 && Opens(s, i, 2)) {
      const auto end = Closing(s, i + 2, "**");
      if (end != std::string::npos) {
        out += "<strong>" + Inline(s.substr(i + 2, end - i - 2)) + "</strong>";
        i = end + 2;
        continue;
      }
    }
    if (s[i] == '*' && s.compare(i, 2, "**") != 0 && Opens(s, i, 1)) {
      const auto end = Closing(s, i + 1, "*");
      if (end != std::string::npos) {
        out += "<em>" + Inline(s.substr(i + 1, end - i - 1)) + "</em>";
        i = end + 1;
        continue;
      }
    }
    if (s[i] == '[' && (i == 0 || s[i - 1] != '!')) {
      const auto mid = s.find(']', i);
      const auto end = mid == std::string::npos || mid + 1 >= s.size() || s[mid + 1] != '(' ? std::string::npos : s.find(')', mid);
      if (end != std::string::npos) {
        const std::string href = s.substr(mid + 2, end - mid - 2);
        out += "<a href=\"" + Escape(href) + "\">" + Inline(s.substr(i + 1, mid - i - 1)) + "</a>";
        i = end + 1;
        continue;
      }
    }
    out += Escape(std::string(1, s[i]));
    ++i;
  }
  return out;
}

std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string t = row;
  const auto a = t.find('|');
  const auto b = t.rfind('|');
  if (a == std::string::npos || b == a) return cells;
  t = t.substr(a + 1, b - a - 1);
  std::size_t begin = 0;
  for (std::size_t bar = t.find('|'); bar != std::string::npos; bar = t.find('|', begin)) {
    cells.push_back(t.substr(begin, bar - begin));
    begin = bar + 1;
  }
  cells.push_back(t.substr(begin));
  for (std::string& c : cells) {
    const auto f = c.find_first_not_of(' ');
    const auto l = c.find_last_not_of(' ');
    c = f == std::string::npos ? "" : c.substr(f, l - f + 1);
  }
  return cells;
}

std::string Html(const std::string& markdown, const fs::path& out_dir) {
  std::vector<std::string> lines;
  {
    std::istringstream in(markdown);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
  }
  std::string body;
  std::string paragraph;
  const auto flush = [&] {
    if (!paragraph.empty()) body += "<p>" + Inline(paragraph) + "</p>\n";
    paragraph.clear();
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (line.empty()) {
      flush();
    } else if (line.rfind("```", 0) == 0) {
      flush();
      body += "<pre><code>";
      for (++i; i < lines.size() && lines[i].rfind("```", 0) != 0; ++i) body += Escape(lines[i]) + "\n";
      body += "</code></pre>\n";
    } else if (line[0] == '#' && line.find_first_not_of('#') != std::string::npos && line.find_first_not_of('#') <= 6 &&
               line[line.find_first_not_of('#')] == ' ') {
      flush();
      const std::size_t level = line.find_first_not_of('#');
      const std::string text = line.substr(level + 1);
      body += fmt::format("<h{0}>{1}</h{0}>\n", level, Inline(text));
    } else if (line.rfind("![", 0) == 0 && line.back() == ')') {
      flush();
      const auto mid = line.find("](");
      std::string src = line.substr(mid + 2, line.size() - mid - 3);
      // Vector figures where there are any.
      if (src.size() > 4 && src.compare(src.size() - 4, 4, ".png") == 0) {
        const std::string svg = src.substr(0, src.size() - 4) + ".svg";
        if (fs::exists(out_dir / svg)) src = svg;
      }
      body += "<figure><img src=\"" + Escape(src) + "\" alt=\"" + Escape(line.substr(2, mid - 2)) + "\"></figure>\n";
    } else if (line[0] == '|' && i + 1 < lines.size() &&
               (lines[i + 1].rfind("|-", 0) == 0 || lines[i + 1].rfind("|:", 0) == 0)) {
      flush();
      body += "<table>\n<thead><tr>";
      for (const std::string& c : Cells(line)) body += "<th>" + Inline(c) + "</th>";
      body += "</tr></thead>\n<tbody>\n";
      for (i += 2; i < lines.size() && !lines[i].empty() && lines[i][0] == '|'; ++i) {
        body += "<tr>";
        for (const std::string& c : Cells(lines[i])) body += "<td>" + Inline(c) + "</td>";
        body += "</tr>\n";
      }
      --i;
      body += "</tbody>\n</table>\n";
    } else if (line.rfind("- ", 0) == 0) {
      flush();
      body += "<ul>\n";
      while (i < lines.size() && lines[i].rfind("- ", 0) == 0) {
        std::string item = lines[i].substr(2);
        while (i + 1 < lines.size() && lines[i + 1].rfind("  ", 0) == 0) item += " " + lines[++i].substr(2);
        body += "<li>" + Inline(item) + "</li>\n";
        ++i;
      }
      --i;
      body += "</ul>\n";
    } else {
      paragraph += (paragraph.empty() ? "" : " ") + line;
    }
  }
  flush();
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
