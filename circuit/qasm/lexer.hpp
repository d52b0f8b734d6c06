#pragma once
// Tokens of OpenQASM 2.0 and 3.0 text, each with its position (internal to circuit/qasm).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qlasim::qasm::detail {

enum class Tok {
  Identifier,  // names, keywords included (the parser tells them apart)
  Integer,     // 0, 42
  Real,        // 1.5, .5, 2e-3
  String,      // "qelib1.inc" (text holds the contents, without quotes)
  Timing,      // 3.0 duration literal: 100ns, 1.5us, 20dt (text as written)
  Symbol,      // ; , ( ) [ ] { } + - * / ^ ** @ = == -> < > <= >= != : ! ~ & | % .
  End,         // end of the text
  Bad,         // a character or construct the lexer cannot read; text says what
};

// 48 bytes: a file of short tokens holds one per 2 bytes or so, all at once. Positions are 32-bit
// (saturating at 2^32-1, reached only past 4 GiB of text).
struct Token {
  Tok kind = Tok::End;
  std::string text;
  std::uint32_t line = 1;
  std::uint32_t column = 1;
};

inline std::uint32_t position32(std::size_t v) noexcept {
  return v > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<std::uint32_t>(v);
}

// Splits `source` into tokens, dropping whitespace and // and /* */ comments. Lexical problems
// (unknown character, unterminated string or comment) become Bad tokens so that the parser reports
// them at their position. The last token is always End. Lines end at "\n", "\r\n" or a lone "\r"
// (for comments and positions alike); a UTF-8 byte-order mark at the start is skipped.
std::vector<Token> tokenize(std::string_view source);

// How a token is shown in "found ..." messages: 'x' for names and symbols, "end of file", ...
std::string describe(const Token& token);

// The token-reading steps both parsers share (the 2.0 parser in parser2_internal.hpp, the 3.0
// syntax pass in parser3.cpp). Parser derives from TokenCursor<Parser> and provides
// `[[noreturn]] void fail(const Token&, const std::string&) const`, which reports the error its way.
// The token list always ends with an End token, and reading past it stays on it.
template <class Parser>
class TokenCursor {
 protected:
  explicit TokenCursor(std::vector<Token> tokens = {Token{}}) : tokens_(std::move(tokens)) {}

  const Token& peek(std::size_t ahead = 0) const { return tokens_[std::min(pos_ + ahead, tokens_.size() - 1)]; }
  const Token& next() {
    const Token& t = tokens_[pos_];
    if (pos_ + 1 < tokens_.size()) ++pos_;
    return t;
  }
  bool at_end() const { return peek().kind == Tok::End; }
  bool is_symbol(std::string_view s) const { return peek().kind == Tok::Symbol && peek().text == s; }
  bool is_word(std::string_view s) const { return peek().kind == Tok::Identifier && peek().text == s; }
  bool accept(std::string_view s) {
    if (!is_symbol(s)) return false;
    next();
    return true;
  }
  bool accept_word(std::string_view s) {
    if (!is_word(s)) return false;
    next();
    return true;
  }
  void expect(std::string_view s) {
    if (!accept(s)) parser().fail(peek(), "expected '" + std::string(s) + "', found " + describe(peek()));
  }
  Token expect_identifier(const std::string& what) {
    const Token& t = peek();
    if (t.kind != Tok::Identifier) parser().fail(t, "expected " + what + ", found " + describe(t));
    return next();
  }

  std::vector<Token> tokens_;
  std::size_t pos_ = 0;

 private:
  const Parser& parser() const { return static_cast<const Parser&>(*this); }
};

}  // namespace qlasim::qasm::detail
