// SPDX-License-Identifier: Apache-2.0
#pragma once
// Well-formedness check of the HTML pages the report tests render (reports and
// evaluation results), shared by report_test.cc and evaluation_result_test.cc.

#include <set>
#include <string>
#include <vector>

namespace apprentice::report::html_check {

// "" when the HTML's elements are balanced (void elements aside, <style>
// content skipped), else the first problem.
inline std::string BalanceError(const std::string& html) {
  static const std::set<std::string> kVoid = {"meta", "br", "hr", "img", "link", "input", "wbr"};
  std::vector<std::string> open;
  size_t i = 0;
  while ((i = html.find('<', i)) != std::string::npos) {
    if (html.compare(i, 2, "<!") == 0) {
      i = html.find('>', i);
      continue;
    }
    const size_t end = html.find('>', i);
    if (end == std::string::npos) return "unterminated tag";
    const std::string tag = html.substr(i, end - i + 1);
    const bool closing = tag[1] == '/';
    const size_t s = closing ? 2 : 1;
    const std::string name = tag.substr(s, tag.find_first_of(" \n/>", s) - s);
    i = end + 1;
    if (closing) {
      if (open.empty() || open.back() != name) {
        return "</" + name + "> closes <" + (open.empty() ? "" : open.back()) + ">";
      }
      open.pop_back();
    } else if (!kVoid.contains(name) && tag[tag.size() - 2] != '/') {
      open.push_back(name);
      if (name == "style") i = html.find("</style>", i);
    }
  }
  return open.empty() ? "" : "unclosed <" + open.back() + ">";
}

}  // namespace apprentice::report::html_check
