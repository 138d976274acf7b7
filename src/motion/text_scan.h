// A small line-aware scanner for the text mocap formats: tokens with their line numbers and
// numbers parsed strictly (a token that is not entirely a number is an error).
#pragma once

#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>

#include "src/core/error.h"
#include "src/core/validate.h"

namespace glamr {

class TextScan {
 public:
  // Two real-world quirks are read with a warning: a UTF-8 byte-order mark at the start (files
  // saved by Windows editors) and classic Mac line endings (a lone CR ends a line).
  TextScan(const std::string& text, std::string where) : s_(Normalized(text, where, &own_)), where_(std::move(where)) {}
  // Next whitespace-separated token on any line ("" at the end of the text).
  std::string_view Token() {
    SkipSpace(true);
    return Word();
  }
  // Next token on the current line only ("" at the end of the line).
  std::string_view TokenOnLine() {
    SkipSpace(false);
    return Word();
  }
  // Moves past the end of the current line.
  void NextLine() {
    while (i_ < s_.size() && s_[i_] != '\n') ++i_;
    if (i_ < s_.size()) {
      ++i_;
      ++line_;
    }
  }
  bool AtEnd() {
    SkipSpace(true);
    return i_ >= s_.size();
  }
  // Whether only blanks remain on the current line.
  bool LineDone() {
    SkipSpace(false);
    return i_ >= s_.size() || s_[i_] == '\n';
  }
  int line() const { return line_; }
  const std::string& where() const { return where_; }
  std::string At() const { return where_ + ":" + std::to_string(line_); }
  double Number(std::string_view tok, const char* what) const {
    if (tok.empty()) throw MakeError(At(), ": expected ", what, ", found the end of the ", i_ >= s_.size() ? "file" : "line");
    char buf[64];
    if (tok.size() >= sizeof(buf)) throw MakeError(At(), ": '", tok, "' is not a number (", what, ")");
    tok.copy(buf, tok.size());
    buf[tok.size()] = 0;
    char* end = nullptr;
    const double v = std::strtod(buf, &end);
    if (end != buf + tok.size() || !(v == v)) throw MakeError(At(), ": '", tok, "' is not a number (", what, ")");
    // inf, 1e999 (strtod's HUGE_VAL) and magnitudes no capture has (1e300) are corrupt data.
    if (!(std::abs(v) <= kMaxAbsMocapValue))
      throw MakeError(At(), ": '", tok, "' (", what, ") is ", std::isfinite(v) ? "beyond the plausible magnitude " + ShortNumber(kMaxAbsMocapValue) : "not finite");
    return v;
  }

 private:
  static const std::string& Normalized(const std::string& text, const std::string& where, std::string* own) {
    static constexpr std::string_view kBom = "\xEF\xBB\xBF";
    const bool bom = std::string_view(text).substr(0, 3) == kBom;
    bool lone_cr = false;
    for (size_t k = 0; k < text.size() && !lone_cr; ++k)
      lone_cr = text[k] == '\r' && (k + 1 == text.size() || text[k + 1] != '\n');
    if (!bom && !lone_cr) return text;
    *own = text.substr(bom ? kBom.size() : 0);
    if (bom) Warn(where + ": starts with a UTF-8 byte-order mark (ignored)");
    if (lone_cr) {
      // CR LF stays one line break (CR is blank space); a CR alone becomes a line break.
      for (size_t k = 0; k < own->size(); ++k)
        if ((*own)[k] == '\r' && (k + 1 == own->size() || (*own)[k + 1] != '\n')) (*own)[k] = '\n';
      Warn(where + ": lines end with a lone CR (classic Mac line endings); read as line breaks");
    }
    return *own;
  }
  void SkipSpace(bool cross_lines) {
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == '\n') {
        if (!cross_lines) return;
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
        return;
      }
      ++i_;
    }
  }
  std::string_view Word() {
    const size_t b = i_;
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') break;
      ++i_;
    }
    return std::string_view(s_).substr(b, i_ - b);
  }
  std::string own_;  // the repaired text, when a quirk was repaired (declared before s_)
  const std::string& s_;
  std::string where_;
  size_t i_ = 0;
  int line_ = 1;
};

}  // namespace glamr
