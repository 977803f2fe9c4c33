#include "markdown_html.h"

#include <cmark-gfm-core-extensions.h>
#include <cmark-gfm-extension_api.h>
#include <cmark-gfm.h>

#include <memory>
#include <new>
#include <stdexcept>
#include <vector>

namespace brachio::report {
namespace {

struct ParserFree {
  void operator()(cmark_parser* parser) const { cmark_parser_free(parser); }
};
struct NodeFree {
  void operator()(cmark_node* node) const { cmark_node_free(node); }
};
struct IterFree {
  void operator()(cmark_iter* iter) const { cmark_iter_free(iter); }
};

// A paragraph whose only child is an image.
bool IsFigure(cmark_node* node) {
  if (cmark_node_get_type(node) != CMARK_NODE_PARAGRAPH) return false;
  cmark_node* child = cmark_node_first_child(node);
  return child != nullptr && cmark_node_get_type(child) == CMARK_NODE_IMAGE && cmark_node_next(child) == nullptr;
}

// Replaces the paragraph around a figure's image by a custom block rendered as <figure>. The
// paragraph is unlinked, not freed: the image's text (its alt) points into the paragraph's
// buffer, so the caller frees it after rendering.
void MakeFigure(cmark_node* paragraph, const FigureSource& figure_source) {
  cmark_node* image = cmark_node_first_child(paragraph);
  const char* url = cmark_node_get_url(image);
  cmark_node_set_url(image, figure_source(url != nullptr ? url : "").c_str());
  cmark_node* figure = cmark_node_new(CMARK_NODE_CUSTOM_BLOCK);
  if (figure == nullptr) throw std::bad_alloc();
  cmark_node_set_on_enter(figure, "<figure>");
  cmark_node_set_on_exit(figure, "</figure>");
  cmark_node_replace(paragraph, figure);
  cmark_node_append_child(figure, image);  // unlinks it from the paragraph
}

}  // namespace

std::string MarkdownToHtml(const std::string& markdown, const FigureSource& figure_source) {
  cmark_gfm_core_extensions_ensure_registered();
  // No CMARK_OPT_UNSAFE: raw HTML and javascript: links are left out of the output.
  const int options = CMARK_OPT_NOBREAKS;
  const std::unique_ptr<cmark_parser, ParserFree> parser(cmark_parser_new(options));
  if (!parser) throw std::bad_alloc();
  cmark_syntax_extension* table = cmark_find_syntax_extension("table");
  if (table == nullptr || cmark_parser_attach_syntax_extension(parser.get(), table) == 0) {
    throw std::runtime_error("libcmark-gfm: the table extension is not available");
  }
  cmark_parser_feed(parser.get(), markdown.data(), markdown.size());
  const std::unique_ptr<cmark_node, NodeFree> document(cmark_parser_finish(parser.get()));
  if (!document) throw std::bad_alloc();

  // The tree must not change while an iterator walks it: collect the figures first.
  std::vector<cmark_node*> figures;
  std::vector<std::unique_ptr<cmark_node, NodeFree>> unlinked;  // freed after rendering
  {
    const std::unique_ptr<cmark_iter, IterFree> iter(cmark_iter_new(document.get()));
    for (cmark_event_type event = cmark_iter_next(iter.get()); event != CMARK_EVENT_DONE;
         event = cmark_iter_next(iter.get())) {
      cmark_node* node = cmark_iter_get_node(iter.get());
      if (event == CMARK_EVENT_ENTER && IsFigure(node)) figures.push_back(node);
    }
  }
  for (cmark_node* paragraph : figures) {
    MakeFigure(paragraph, figure_source);
    unlinked.emplace_back(paragraph);
  }

  cmark_mem* mem = cmark_get_default_mem_allocator();
  char* html = cmark_render_html_with_mem(document.get(), options, cmark_parser_get_syntax_extensions(parser.get()), mem);
  if (html == nullptr) throw std::bad_alloc();
  std::string out(html);
  mem->free(html);
  return out;
}

}  // namespace brachio::report
