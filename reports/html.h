#ifndef DEMOPLAN_REPORTS_HTML_H_
#define DEMOPLAN_REPORTS_HTML_H_

#include <string>
#include <vector>

namespace demoplan {

// Text with &, <, >, " and ' replaced by entities.
std::string HtmlEscape(const std::string& text);

// A self-contained HTML page (inline style, no scripts, relative links)
// that opens from disk with its figures beside it.
class HtmlPage {
 public:
  explicit HtmlPage(std::string title);

  void Heading(int level, const std::string& text, const std::string& id = "");
  void Paragraph(const std::string& text);  // escaped
  void Raw(const std::string& html);        // as is
  // A table; `numeric` columns are right-aligned. Cells are escaped.
  void Table(const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows,
             const std::vector<bool>& numeric = {}, const std::string& caption = "");
  // A figure file beside the page, shown at its own size (100 % zoom),
  // with a link to its vector version when there is one.
  void Figure(const std::string& file, int width, int height, const std::string& caption,
              const std::string& vector_file = "");
  void Note(const std::string& text);  // a greyed remark, escaped

  // The figure files the page names, in order.
  const std::vector<std::string>& figures() const { return figures_; }
  std::string Str() const;
  // What was added, without the page around it: a fragment to place in
  // another page.
  const std::string& Body() const { return body_; }

 private:
  std::string title_;
  std::string body_;
  std::vector<std::string> figures_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_REPORTS_HTML_H_
