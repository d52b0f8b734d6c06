#include "circuit/qasm/lexer.hpp"

#include <cctype>

namespace qlasim::qasm::detail {
namespace {

bool ident_start(unsigned char c) { return std::isalpha(c) || c == '_' || c >= 0x80; }
bool ident_char(unsigned char c) { return std::isalnum(c) || c == '_' || c >= 0x80; }
bool digit(unsigned char c) { return std::isdigit(c) != 0; }

// Length (2 to 4) of the well-formed UTF-8 sequence of a non-ASCII character at s[pos], or 0 when
// the bytes there are not one (a stray continuation byte, an overlong or truncated sequence, a
// surrogate, a code point above U+10FFFF).
std::size_t utf8_length(std::string_view s, std::size_t pos) {
  const auto at = [&](std::size_t k) { return pos + k < s.size() ? static_cast<unsigned char>(s[pos + k]) : 0U; };
  const unsigned lead = at(0);
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    n = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    n = 3;
    if (lead == 0xE0) lo = 0xA0;
    if (lead == 0xED) hi = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    n = 4;
    if (lead == 0xF0) lo = 0x90;
    if (lead == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (at(1) < lo || at(1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (at(k) < 0x80 || at(k) > 0xBF) return 0;
  return n;
}

std::string hex_byte(unsigned char c) {
  const char* digits = "0123456789ABCDEF";
  return std::string("0x") + digits[c >> 4] + digits[c & 15];
}

class Lexer {
 public:
  explicit Lexer(std::string_view s) : s_(s) {
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // a UTF-8 byte-order mark: not part of the text
  }

  std::vector<Token> run() {
    std::vector<Token> out;
    while (true) {
      skip_space_and_comments(out);
      Token t;
      t.line = position32(line_);
      t.column = position32(col_);
      if (pos_ >= s_.size()) {
        t.kind = Tok::End;
        out.push_back(std::move(t));
        return out;
      }
      const auto c = static_cast<unsigned char>(s_[pos_]);
      if (c >= 0x80 && utf8_length(s_, pos_) == 0) {
        t.kind = Tok::Bad;
        t.text = "invalid UTF-8 byte " + hex_byte(c) + " (OpenQASM text must be UTF-8)";
        take();
      } else if (ident_start(c)) {
        t.kind = Tok::Identifier;
        identifier(t);
      } else if (digit(c) || (c == '.' && pos_ + 1 < s_.size() && digit(static_cast<unsigned char>(s_[pos_ + 1])))) {
        number(t);
      } else if (c == '"' || c == '\'') {
        string(t, static_cast<char>(c));
      } else {
        symbol(t);
      }
      out.push_back(std::move(t));
    }
  }

 private:
  char peek(std::size_t ahead = 0) const { return pos_ + ahead < s_.size() ? s_[pos_ + ahead] : '\0'; }
  // A line ends at "\n", "\r\n" or a lone "\r" (old Mac files).
  bool at_line_end() const { return peek() == '\n' || peek() == '\r'; }
  char take() {
    const char c = s_[pos_++];
    if (c == '\n' || (c == '\r' && peek() != '\n')) {
      ++line_;
      col_ = 1;
    } else if (c == '\r') {
      // the '\n' of "\r\n" ends the line
    } else if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) {
      ++col_;  // count UTF-8 sequences as one column
    }
    return c;
  }

  // Letters, digits, '_' and whole well-formed UTF-8 characters; stops before an invalid byte,
  // which becomes a Bad token of its own.
  void identifier(Token& t) {
    while (pos_ < s_.size()) {
      const auto c = static_cast<unsigned char>(s_[pos_]);
      if (!ident_char(c)) return;
      const std::size_t n = c >= 0x80 ? utf8_length(s_, pos_) : 1;
      if (n == 0) return;
      for (std::size_t k = 0; k < n; ++k) t.text += take();
    }
  }

  void skip_space_and_comments(std::vector<Token>& out) {
    while (pos_ < s_.size()) {
      const char c = peek();
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        take();
      } else if (c == '/' && peek(1) == '/') {
        while (pos_ < s_.size() && !at_line_end()) take();
      } else if (c == '/' && peek(1) == '*') {
        Token t;
        t.line = position32(line_);
        t.column = position32(col_);
        take();
        take();
        bool closed = false;
        while (pos_ < s_.size()) {
          if (peek() == '*' && peek(1) == '/') {
            take();
            take();
            closed = true;
            break;
          }
          take();
        }
        if (!closed) {
          t.kind = Tok::Bad;
          t.text = "unterminated /* comment";
          out.push_back(std::move(t));
        }
      } else {
        return;
      }
    }
  }

  void number(Token& t) {
    t.kind = Tok::Integer;
    if (peek() == '0' && (peek(1) == 'x' || peek(1) == 'X' || peek(1) == 'b' || peek(1) == 'B' || peek(1) == 'o' ||
                          peek(1) == 'O')) {
      // 3.0 hexadecimal, binary and octal integers: 0xFF, 0b1010, 0o17 (digits checked by the parser).
      t.text += take();
      t.text += take();
      while (std::isalnum(static_cast<unsigned char>(peek())) || peek() == '_') {
        const char c = take();
        if (c != '_') t.text += c;
      }
      return;
    }
    while (digit(static_cast<unsigned char>(peek())) || peek() == '_') {
      const char c = take();
      if (c != '_') t.text += c;
    }
    if (peek() == '.') {
      t.kind = Tok::Real;
      t.text += take();
      // 3.0 allows '_' between digits here too (1_000.000_1); it is not part of the value.
      while (digit(static_cast<unsigned char>(peek())) || (peek() == '_' && digit(static_cast<unsigned char>(peek(1))))) {
        const char c = take();
        if (c != '_') t.text += c;
      }
    }
    if ((peek() == 'e' || peek() == 'E') &&
        (digit(static_cast<unsigned char>(peek(1))) ||
         ((peek(1) == '+' || peek(1) == '-') && digit(static_cast<unsigned char>(peek(2)))))) {
      t.kind = Tok::Real;
      t.text += take();
      if (peek() == '+' || peek() == '-') t.text += take();
      while (digit(static_cast<unsigned char>(peek())) || (peek() == '_' && digit(static_cast<unsigned char>(peek(1))))) {
        const char c = take();
        if (c != '_') t.text += c;
      }
    }
    for (std::string_view unit : {"ns", "us", "\xC2\xB5s", "ms", "s", "dt"}) {
      // 3.0 durations: a number glued to a time unit.
      if (s_.substr(pos_, unit.size()) == unit &&
          (pos_ + unit.size() >= s_.size() || !ident_char(static_cast<unsigned char>(s_[pos_ + unit.size()])))) {
        for (std::size_t k = 0; k < unit.size(); ++k) t.text += take();
        t.kind = Tok::Timing;
        return;
      }
    }
    if (ident_start(static_cast<unsigned char>(peek()))) {
      // "2pi" or "12abc": not a number and not a name.
      t.kind = Tok::Bad;
      const std::size_t digits = t.text.size();
      identifier(t);
      t.text = t.text.substr(digits) == "im"
                   ? "imaginary number '" + t.text + "' is not supported (qlasim has no complex values)"
                   : "malformed number '" + t.text + "'";
    }
  }

  void string(Token& t, char quote) {
    take();
    while (pos_ < s_.size() && peek() != quote && !at_line_end()) t.text += take();
    if (peek() != quote) {
      t.kind = Tok::Bad;
      t.text = "unterminated string";
      return;
    }
    take();
    t.kind = Tok::String;
  }

  void symbol(Token& t) {
    static constexpr std::string_view three[] = {"<<=", ">>=", "**="};
    static constexpr std::string_view two[] = {"**", "==", "->", "<=", ">=", "!=", "&&", "||", "<<", ">>", "++",
                                               "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^="};
    t.kind = Tok::Symbol;
    for (auto s : three)
      if (peek() == s[0] && peek(1) == s[1] && peek(2) == s[2]) {
        take();
        take();
        take();
        t.text = std::string(s);
        return;
      }
    for (auto s : two)
      if (peek() == s[0] && peek(1) == s[1]) {
        take();
        take();
        t.text = std::string(s);
        return;
      }
    static constexpr std::string_view one = ";,()[]{}+-*/^@=<>:!~&|%.#$?";
    const char c = peek();
    if (one.find(c) != std::string_view::npos) {
      t.text = std::string(1, take());
      return;
    }
    t.kind = Tok::Bad;
    const auto u = static_cast<unsigned char>(take());
    static constexpr char hex[] = "0123456789abcdef";
    t.text = "unexpected character ";
    if (std::isprint(u)) {
      t.text += '\'';
      t.text += static_cast<char>(u);
      t.text += '\'';
    } else {
      t.text += "0x";
      t.text += hex[u >> 4];
      t.text += hex[u & 15];
    }
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t col_ = 1;
};

}  // namespace

std::vector<Token> tokenize(std::string_view source) { return Lexer(source).run(); }

std::string describe(const Token& t) {
  switch (t.kind) {
    case Tok::End: return "end of file";
    case Tok::String: return "string \"" + t.text + "\"";
    case Tok::Integer:
 case Tok::Timing:
    case Tok::Real: return "number '" + (t.text.size() > 40 ? t.text.substr(0, 40) + "..." : t.text) + "'";
    case Tok::Bad: return t.text;
    default: return "'" + (t.text.size() > 40 ? t.text.substr(0, 40) + "..." : t.text) + "'";
  }
}

}  // namespace qlasim::qasm::detail
