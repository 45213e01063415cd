#include "reports/html.h"

namespace demoplan {

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

HtmlPage::HtmlPage(std::string title) : title_(std::move(title)) {}

void HtmlPage::Heading(int level, const std::string& text, const std::string& id) {
  const std::string tag = "h" + std::to_string(level);
  body_ += "<" + tag + (id.empty() ? "" : " id=\"" + HtmlEscape(id) + "\"") + ">" +
           HtmlEscape(text) + "</" + tag + ">\n";
}

void HtmlPage::Paragraph(const std::string& text) { body_ += "<p>" + HtmlEscape(text) + "</p>\n"; }

void HtmlPage::Raw(const std::string& html) { body_ += html; }

void HtmlPage::Note(const std::string& text) {
  body_ += "<p class=\"note\">" + HtmlEscape(text) + "</p>\n";
}

void HtmlPage::Table(const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows,
                     const std::vector<bool>& numeric, const std::string& caption) {
  auto cell = [&](const std::string& tag, std::size_t column, const std::string& text) {
    const bool right = column < numeric.size() && numeric[column];
    return "<" + tag + (right ? " class=\"num\"" : "") + ">" + HtmlEscape(text) + "</" + tag + ">";
  };
  body_ += "<table>\n";
  if (!caption.empty()) body_ += "<caption>" + HtmlEscape(caption) + "</caption>\n";
  body_ += "<tr>";
  for (std::size_t c = 0; c < header.size(); ++c) body_ += cell("th", c, header[c]);
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (std::size_t c = 0; c < row.size(); ++c) body_ += cell("td", c, row[c]);
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlPage::Figure(const std::string& file, int width, int height, const std::string& caption,
                      const std::string& vector_file) {
  figures_.push_back(file);
  if (!vector_file.empty()) figures_.push_back(vector_file);
  const std::string link =
      vector_file.empty() ? "" : " <a href=\"" + HtmlEscape(vector_file) + "\">SVG</a>";
  body_ += "<figure><img src=\"" + HtmlEscape(file) + "\" width=\"" + std::to_string(width) +
           "\" height=\"" + std::to_string(height) + "\" alt=\"" + HtmlEscape(caption) +
           "\"><figcaption>" + HtmlEscape(caption) + link + "</figcaption></figure>\n";
}

std::string HtmlPage::Str() const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         HtmlEscape(title_) +
         "</title>\n<style>\n"
         "body { font-family: sans-serif; margin: 24px auto; max-width: 1560px; padding: 0 16px;"
         " color: #1a1a1a; line-height: 1.4; }\n"
         "h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }\n"
         "table { border-collapse: collapse; margin: 0.8em 0 1.4em; font-size: 0.92em; }\n"
         "caption { text-align: left; font-weight: bold; padding-bottom: 4px; }\n"
         "th, td { border: 1px solid #d0d0d0; padding: 3px 9px; text-align: left;"
         " vertical-align: top; }\n"
         "th { background: #f0f0f0; } td.num, th.num { text-align: right;"
         " font-variant-numeric: tabular-nums; }\n"
         "figure { margin: 1em 0 2em; } img { max-width: 100%; height: auto;"
         " border: 1px solid #e4e4e4; }\n"
         "figcaption { color: #444; font-size: 0.92em; max-width: 1000px; }\n"
         ".note { color: #666; font-size: 0.92em; } code { font-size: 0.95em; }\n"
         "nav a { margin-right: 1em; } tr.changed td { font-weight: bold; }\n"
         "</style>\n</head>\n<body>\n<h1>" +
         HtmlEscape(title_) + "</h1>\n" + body_ + "</body>\n</html>\n";
}

}  // namespace demoplan
