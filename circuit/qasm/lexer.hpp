#pragma once
// Tokens of OpenQASM 2.0 and 3.0 text, each with its position (internal to circuit/qasm).
#include <cstddef>
#include <string>
#include <string_view>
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

struct Token {
  Tok kind = Tok::End;
  std::string text;
  std::size_t line = 1;
  std::size_t column = 1;
};

// Splits `source` into tokens, dropping whitespace and // and /* */ comments. Lexical problems
// (unknown character, unterminated string or comment) become Bad tokens so that the parser reports
// them at their position. The last token is always End. Lines end at "\n", "\r\n" or a lone "\r"
// (for comments and positions alike); a UTF-8 byte-order mark at the start is skipped.
std::vector<Token> tokenize(std::string_view source);

// How a token is shown in "found ..." messages: 'x' for names and symbols, "end of file", ...
std::string describe(const Token& token);

}  // namespace qlasim::qasm::detail
