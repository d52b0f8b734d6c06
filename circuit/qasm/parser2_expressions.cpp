// The OpenQASM 2.0 reader: parameter expressions. Parsing them into trees (flat chains for sums and
// products, nesting bounded by Limits::max_expression_depth) and evaluating them.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "circuit/qasm/parser2_internal.hpp"

namespace qlasim::qasm::detail::qasm2 {

ExprPtr Parser::expression() {
  ExprPtr e = additive(0);
  return e;
}

ExprPtr Parser::node(Expr::Op op, const Token& at, ExprPtr a, ExprPtr b) {
  auto e = std::make_unique<Expr>();
  e->op = op;
  e->line = at.line;
  e->column = at.column;
  e->a = std::move(a);
  e->b = std::move(b);
  return e;
}

// Appends `term` to the chain `e` (of kind `op`), making `e` a chain node first if it is not one.
void Parser::chain(ExprPtr& e, Expr::Op op, const Token& at, bool inverse, ExprPtr term) {
  if (e->op != op) {
    ExprPtr c = node(op, at);
    c->terms.push_back(std::move(e));
    c->inverse.push_back(0);
    e = std::move(c);
  }
  e->terms.push_back(std::move(term));
  e->inverse.push_back(inverse ? 1 : 0);
}

void Parser::check_depth(int depth, const Token& at) {
  if (depth > limits_.max_expression_depth)
    fail(at, "expression is nested deeper than " + std::to_string(limits_.max_expression_depth) + " levels");
}

// `depth` is the real nesting: parentheses, function calls, unary operators and exponents each
// add a level; the terms of a flat chain are all at the chain's level.
ExprPtr Parser::additive(int depth) {
  ExprPtr e = multiplicative(depth);
  const Token first_op = peek();
  while (is_symbol("+") || is_symbol("-")) {
    const bool minus = next().text == "-";
    ExprPtr r = multiplicative(depth);
    chain(e, Expr::Sum, first_op, minus, std::move(r));
  }
  return e;
}

ExprPtr Parser::multiplicative(int depth) {
  ExprPtr e = unary(depth);
  const Token first_op = peek();
  while (is_symbol("*") || is_symbol("/")) {
    const bool divide = next().text == "/";
    ExprPtr r = unary(depth);
    chain(e, Expr::Product, first_op, divide, std::move(r));
  }
  return e;
}

ExprPtr Parser::unary(int depth) {
  check_depth(depth, peek());
  if (is_symbol("-")) {
    const Token op = next();
    return node(Expr::Neg, op, unary(depth + 1));
  }
  if (is_symbol("+")) {
    next();
    return unary(depth + 1);
  }
  return power(depth);
}

ExprPtr Parser::power(int depth) {
  ExprPtr base = primary(depth);
  if (is_symbol("^")) {
    const Token op = next();
    ExprPtr exponent = unary(depth + 1);  // right associative: a^b^c = a^(b^c)
    return node(Expr::Pow, op, std::move(base), std::move(exponent));
  }
  return base;
}

ExprPtr Parser::primary(int depth) {
  check_depth(depth, peek());
  const Token t = peek();
  if (t.kind == Tok::Integer || t.kind == Tok::Real) {
    next();
    double v = 0.0;
    const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    if (r.ec == std::errc::result_out_of_range || !std::isfinite(v))
      fail(t, "number '" + (t.text.size() > 40 ? t.text.substr(0, 40) + "..." : t.text) +
                  "' is out of the range of a double (about 1.8e308)");
    if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) fail(t, "malformed number '" + t.text + "'");
    auto e = node(Expr::Number, t);
    e->value = v;
    return e;
  }
  if (t.kind == Tok::Symbol && t.text == "(") {
    next();
    ExprPtr e = additive(depth + 1);
    expect(")");
    return e;
  }
  if (t.kind == Tok::Identifier) {
    next();
    if (t.text == "pi" || t.text == "π") {
      auto e = node(Expr::Number, t);
      e->value = std::numbers::pi;
      return e;
    }
    static const std::map<std::string, Fn> fns = {{"sin", Fn::Sin}, {"cos", Fn::Cos}, {"tan", Fn::Tan},
                                                  {"exp", Fn::Exp}, {"ln", Fn::Ln},   {"sqrt", Fn::Sqrt}};
    const auto f = fns.find(t.text);
    if (f != fns.end()) {
      expect("(");
      ExprPtr arg = additive(depth + 1);
      expect(")");
      auto e = node(Expr::Call, t, std::move(arg));
      e->fn = f->second;
      return e;
    }
    if (params_) {
      const auto p = std::find(params_->begin(), params_->end(), t.text);
      if (p != params_->end()) {
        auto e = node(Expr::Param, t);
        e->param = static_cast<int>(p - params_->begin());
        return e;
      }
    }
    fail(t, "undefined name '" + t.text + "' in a parameter expression" +
                (params_ ? "" : " (only numbers, pi and functions are allowed outside gate definitions)"));
  }
  fail(t, "expected a parameter expression, found " + describe(t));
}

double Parser::evaluate(const Expr& e, const std::vector<double>& env) const {
  switch (e.op) {
    case Expr::Number: return e.value;
    case Expr::Param: return env[static_cast<std::size_t>(e.param)];
    case Expr::Neg: return -evaluate(*e.a, env);
    case Expr::Sum: {
      double v = evaluate(*e.terms[0], env);
      for (std::size_t i = 1; i < e.terms.size(); ++i) {
        const double t = evaluate(*e.terms[i], env);
        v = e.inverse[i] ? v - t : v + t;
      }
      return v;
    }
    case Expr::Product: {
      double v = evaluate(*e.terms[0], env);
      for (std::size_t i = 1; i < e.terms.size(); ++i) {
        const double t = evaluate(*e.terms[i], env);
        v = e.inverse[i] ? v / t : v * t;
      }
      return v;
    }
    case Expr::Pow: return std::pow(evaluate(*e.a, env), evaluate(*e.b, env));  // value_of checks it is finite
    case Expr::Call: {
      const double x = evaluate(*e.a, env);
      switch (e.fn) {
        case Fn::Sin: return std::sin(x);
        case Fn::Cos: return std::cos(x);
        case Fn::Tan: return std::tan(x);
        case Fn::Exp: return std::exp(x);
        case Fn::Ln: return std::log(x);
        case Fn::Sqrt: return std::sqrt(x);
      }
    }
  }
  return 0.0;
}

// Evaluates and insists on a finite result (NaN and infinities are refused at their position).
double Parser::value_of(const Expr& e, const std::vector<double>& env, const Token& call) const {
  const double v = evaluate(e, env);
  if (!std::isfinite(v)) {
    std::ostringstream s;
    if (std::isnan(v)) s << "nan";
    else s << v;
    if (gate_stack_.empty())
      throw Failure{ParseError(file_, e.line, e.column, "parameter evaluates to " + s.str() + ", a gate parameter must be finite")};
    throw Failure{ParseError(gate_stack_.back()->file, e.line, e.column,
                             "parameter evaluates to " + s.str() + " in gate '" + gate_stack_.back()->name + "' called at " +
                                 file_ + ":" + std::to_string(call.line) + ":" + std::to_string(call.column) +
                                 ", a gate parameter must be finite")};
  }
  return v;
}

}  // namespace qlasim::qasm::detail::qasm2
