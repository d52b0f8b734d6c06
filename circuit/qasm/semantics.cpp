// OpenQASM 3 semantics: running the program. The Interpreter's top level and error recovery,
// statements, control flow and subroutines, and the entry points load_program / run_program.
// (semantics_internal.hpp describes the two modes, Lower and Run.)
#include <filesystem>
#include <functional>

#include "circuit/qasm/semantics_internal.hpp"
#include "circuit/qasm/parser3.hpp"

namespace qlasim::qasm::detail {

Interpreter::Interpreter(const Loaded& program, Mode mode, Machine* machine) : p_(program), mode_(mode), machine_(machine) {
  scopes_.emplace_back();
  define_library(builtin_gates(3));
}

// Lower mode: the circuit, or Dynamic's reason. Errors go to `errors`.
void Interpreter::lower(std::vector<ParseError>& errors, std::optional<Circuit>& circuit, std::optional<ParseError>& reason) {
  try {
    run_top(p_.files.front().statements, errors);
  } catch (const Dynamic& d) {
    reason = d.reason;
    num_clbits_out_ = num_clbits_;
    return;
  }
  if (!errors.empty()) return;
  circuit = build(errors);
  num_clbits_out_ = num_clbits_;
}

void Interpreter::run(std::vector<std::uint8_t>& clbits) {
  std::vector<ParseError> errors;
  run_top(p_.files.front().statements, errors);
  if (!errors.empty()) throw ParseErrors(errors);
  clbits.assign(clbit_.begin(), clbit_.end());
}

// -------------------------------------------------------------------------------------------
// Top level, errors and recovery.

void Interpreter::run_top(const ast::Block& statements, std::vector<ParseError>& errors) {
  for (const auto& s : statements) {
    try {
      exec(*s);
    } catch (const Ended&) {
      return;
    } catch (const Suppressed&) {
      note_failed(*s);
    } catch (const Failure& f) {
      if (mode_ == Mode::Run) throw ParseErrors({f.error});
      errors.push_back(f.error);
      note_failed(*s);
      if (errors.size() >= p_.limits.max_errors) return;
    } catch (const ParseErrors& e) {
      if (mode_ == Mode::Run) throw;
      for (const auto& x : e.errors()) errors.push_back(x);
      if (errors.size() >= p_.limits.max_errors) return;
    }
    reset_after_error();
  }
}

void Interpreter::reset_after_error() {
  while (scopes_.size() > 1) scopes_.pop_back();
  frame_base_ = 0;
  gate_frame_ = false;
  collect_ = nullptr;
  cond_.reset();
  call_depth_ = 0;
}

// A declaration that failed: its later uses are not reported again.
void Interpreter::note_failed(const Stmt& s) {
  switch (s.kind) {
    case Stmt::Decl: case Stmt::OldReg: case Stmt::Alias: case Stmt::GateDef: case Stmt::Def: case Stmt::Extern:
      if (!scopes_.front().count(s.name) && !(gates_.count(s.name) && !gates_.at(s.name).lib)) failed_.insert(s.name);
      break;
    default: break;
  }
}

// -------------------------------------------------------------------------------------------
// Statements.

Flow Interpreter::exec_block(const ast::Block& b) {
  ScopeGuard g(*this);
  for (const auto& s : b) {
    const Flow f = exec(*s);
    if (f != Flow::Normal) return f;
  }
  return Flow::Normal;
}

bool Interpreter::allowed_in_gate(const Stmt& s) {
  return s.kind == Stmt::GateCall || s.kind == Stmt::GPhase || s.kind == Stmt::Barrier || s.kind == Stmt::For ||
         s.kind == Stmt::Scope || s.kind == Stmt::Ignored;
}

Flow Interpreter::exec(const Stmt& s) {
  Nest nest(*this, s.pos);
  if (collect_ && !allowed_in_gate(s))
    fail(s.pos, std::string(statement_name(s)) + " is not allowed inside a gate definition (only gate calls, gphase, "
                "barrier and for loops are)");
  switch (s.kind) {
    case Stmt::Include: include(s); return Flow::Normal;
    case Stmt::Decl: declaration(s); return Flow::Normal;
    case Stmt::OldReg: old_register(s); return Flow::Normal;
    case Stmt::Alias: alias(s); return Flow::Normal;
    case Stmt::Assign: assignment(s); return Flow::Normal;
    case Stmt::MeasureArrow: measure_into(*s.args[0], s.target.get(), s.pos); return Flow::Normal;
    case Stmt::GateCall: gate_call(s); return Flow::Normal;
    case Stmt::GPhase: gphase(s); return Flow::Normal;
    case Stmt::Reset: reset(s); return Flow::Normal;
    case Stmt::Barrier: barrier(s); return Flow::Normal;
    case Stmt::Delay:
      for (const auto& a : s.args) resolve(*a);
      return Flow::Normal;  // timing has no effect on an ideal simulator
    case Stmt::GateDef: gate_definition(s); return Flow::Normal;
    case Stmt::Def: subroutine_definition(s); return Flow::Normal;
    case Stmt::Extern: {
      if (!top_level()) fail(s.pos, "'extern' is only allowed at the top level");
      Symbol sym;
      sym.kind = Symbol::Extern;
      sym.def = &s;
      declare(s.name, sym, s.pos);
      return Flow::Normal;
    }
    case Stmt::If: return if_statement(s);
    case Stmt::For: return for_statement(s);
    case Stmt::While: return while_statement(s);
    case Stmt::Break: return Flow::Break;
    case Stmt::Continue: return Flow::Continue;
    case Stmt::End:
      // Ends the program from any scope (classical.rst), subroutines included: unwinds to run_top.
      if (cond_) dynamic(s.pos, "'end' under a condition on measured bits");
      throw Ended{};
    case Stmt::Return:
      if (call_depth_ == 0) fail(s.pos, "'return' outside a subroutine");
      if (s.value) return_value_ = eval_or_measure(*s.value);
      else return_value_.reset();
      return Flow::Return;
    case Stmt::Switch: return switch_statement(s);
    case Stmt::Scope:
    case Stmt::Box: return exec_block(s.body);
    case Stmt::ExprStmt: eval(*s.value); return Flow::Normal;
    case Stmt::Ignored: return Flow::Normal;
  }
  return Flow::Normal;
}

const char* Interpreter::statement_name(const Stmt& s) {
  switch (s.kind) {
    case Stmt::MeasureArrow: return "'measure'";
    case Stmt::Reset: return "'reset'";
    case Stmt::Decl: case Stmt::OldReg: return "a declaration";
    case Stmt::Assign: return "an assignment";
    case Stmt::If: return "'if'";
    case Stmt::While: return "'while'";
    case Stmt::GateDef: return "a gate definition";
    case Stmt::Def: return "'def'";
    default: return "this statement";
  }
}

void Interpreter::include(const Stmt& s) {
  if (!top_level()) fail(s.pos, "'include' is only allowed at the top level");
  if (s.name == "stdgates.inc") {
    if (!stdgates_) define_library(standard_library(3));
    stdgates_ = true;
    return;
  }
  if (s.name == "qelib1.inc") fail(s.pos, "'qelib1.inc' is the OpenQASM 2.0 library; OpenQASM 3 includes \"stdgates.inc\"");
  const auto it = p_.includes.find(&s);
  if (it == p_.includes.end()) throw Suppressed{};  // the include's own error is already reported
  run_top_included(p_.files[static_cast<std::size_t>(it->second)].statements);
}

void Interpreter::run_top_included(const ast::Block& b) {
  for (const auto& s : b) exec(*s);
}

// -------------------------------------------------------------------------------------------
// Control flow.

void Interpreter::step(const ast::Pos& pos) {
  if (++iterations_ > p_.limits.max_loop_iterations)
    throw ResourceLimit(where(pos) + ": loops ran more than " + std::to_string(p_.limits.max_loop_iterations) +
                        " iterations, the limit (Limits::max_loop_iterations)");
}

// Only quantum operations: a body that can run under a Circuit condition.
bool Interpreter::quantum_only(const ast::Block& b) {
  for (const auto& st : b) {
    switch (st->kind) {
      case Stmt::GateCall: case Stmt::GPhase: case Stmt::Reset: case Stmt::Barrier: case Stmt::Delay:
      case Stmt::MeasureArrow: case Stmt::Ignored: break;
      case Stmt::Assign:
        if (st->value->kind != Expr::Measure) return false;
        break;
      case Stmt::Scope: case Stmt::Box:
        if (!quantum_only(st->body)) return false;
        break;
      default: return false;
    }
  }
  return true;
}

Flow Interpreter::if_statement(const Stmt& s) {
  const Val c = eval(s.value ? *s.value : *s.target);
  // A test of top-level bits with a purely quantum body stays a Circuit condition even when the
  // bits are known (never measured yet): the lowered circuit keeps the program's structure.
  const bool keep = mode_ == Mode::Lower && !cond_ && !collect_ && quantum_only(s.body) && quantum_only(s.else_body) &&
                    as_condition(*s.value, false) && (s.else_body.empty() || as_condition(*s.value, true));
  if (c.known && !keep)
    return truthy(c) ? exec_block(s.body) : (s.else_body.empty() ? Flow::Normal : exec_block(s.else_body));
  // Lower mode, condition on measured bits: keep it as Circuit conditions if it has that shape.
  if (cond_) dynamic(s.pos, "an 'if' nested in an 'if' on measured bits");
  std::optional<Condition> yes = as_condition(*s.value, false), no;
  if (!yes) dynamic(s.value->pos, "this condition (a Circuit can test a bit register against a number, or one bit)");
  if (!s.else_body.empty()) {
    no = as_condition(*s.value, true);
    if (!no) dynamic(s.pos, "'else' after a condition on a register (only a single-bit test has a Circuit complement)");
  }
  auto under = [&](const Condition& k, const ast::Block& b) {
    cond_ = k;
    struct Clear {
      std::optional<Condition>& c;
      ~Clear() { c.reset(); }
    } clear{cond_};
    const Flow f = exec_block(b);
    if (f != Flow::Normal) dynamic(s.pos, "'break', 'continue' or 'return' under a condition");
  };
  under(*yes, s.body);
  if (no) under(*no, s.else_body);
  return Flow::Normal;
}

// `c == n`, `n == c`, `c[i] == n`, `c != n` (one bit), `c[i]`, `!c[i]`, `c` (one bit) on
// top-level bits: the Condition (negated for the else branch), or nothing.
std::optional<Condition> Interpreter::as_condition(const Expr& e, bool negate) {
  auto bits = [&](const Expr& x) -> std::optional<std::pair<int, int>> {
    const Expr* base = x.kind == Expr::Index ? x.args[0].get() : &x;
    if (base->kind != Expr::Name) return std::nullopt;
    Symbol* s = find(base->text);
    if (!s || s->kind != Symbol::Var || s->type.b != B::Bit || s->clbit < 0) return std::nullopt;
    if (x.kind == Expr::Name) {
      if (!s->bits.empty()) return std::nullopt;  // an alias of bits not in one run
      return std::make_pair(s->clbit, s->type.w);
    }
    if (x.args.size() != 2 || x.args[1]->kind == Expr::Range || x.args[1]->kind == Expr::Set) return std::nullopt;
    return std::make_pair(clbit_of(*s, bit_indices(*s, base->text, x).front()), 1);
  };
  auto make_cond = [&](std::pair<int, int> b, std::uint64_t v, bool neg) -> std::optional<Condition> {
    if (b.second > 64) return std::nullopt;
    if (b.second < 64 && (v >> b.second) != 0) v = ~std::uint64_t{0};  // can never hold
    if (neg) {
      if (b.second != 1 || v > 1) return std::nullopt;
      v ^= 1;
    }
    if (v == ~std::uint64_t{0}) return std::nullopt;
    return Condition{b.first, b.second, v};
  };
  if (e.kind == Expr::Unary && e.text == "!") return as_condition(*e.args[0], !negate);
  if (e.kind == Expr::Binary && (e.text == "==" || e.text == "!=")) {
    for (int side = 0; side < 2; ++side) {
      const auto b = bits(*e.args[side]);
      if (!b) continue;
      const Val v = eval(*e.args[1 - side]);
      if (!v.known || !is_integer(v.t.b)) return std::nullopt;
      return make_cond(*b, v.u, negate != (e.text == "!="));
    }
    return std::nullopt;
  }
  const auto b = bits(e);
  if (b && b->second == 1) return make_cond(*b, 1, negate);
  return std::nullopt;
}

Flow Interpreter::loop_body(const Stmt& s, const std::function<void()>& bind) {
  ScopeGuard g(*this);
  bind();
  for (const auto& st : s.body) {
    const Flow f = exec(*st);
    if (f != Flow::Normal) return f;
  }
  return Flow::Normal;
}

Flow Interpreter::for_statement(const Stmt& s) {
  Ty vt{B::Int, 0, false};
  if (s.type.base != ast::Type::None) vt = resolve_type(s.type);
  // One iteration with the loop variable bound to `v`; false when the loop must stop.
  Flow result = Flow::Normal;
  auto iterate = [&](const Val& v) {
    step(s.pos);
    const Flow f = loop_body(s, [&] {
      Symbol var;
      var.kind = Symbol::Var;
      var.type = vt;
      var.value = convert(v, vt, s.pos);
      scopes_.back()[s.name] = var;
    });
    if (f == Flow::Return) result = f;
    return f != Flow::Break && f != Flow::Return;
  };
  const Expr& it = *s.value;
  if (it.kind == Expr::Range) {
    auto value = [&](const Expr* x, long long dflt) -> long long {
      if (!x) return dflt;
      const Val v = eval(*x);
      if (!v.known) dynamic(x->pos, "a loop bound");
      if (!is_integer(v.t.b)) fail(x->pos, "a range bound must be an integer, found " + type_name(v.t));
      return as_int(v);
    };
    if (!it.args[0] || !it.args[2]) fail(it.pos, "a loop range needs a start and a stop");
    const long long a = value(it.args[0].get(), 0), st = value(it.args[1].get(), 1), b = value(it.args[2].get(), 0);
    if (st == 0) fail(it.args[1]->pos, "a range step cannot be 0");
    if (st > 0 ? a <= b : a >= b)
      for (long long i = a; iterate(make({B::Int, 0, false}, static_cast<std::uint64_t>(i))) && range_next(i, st, b);) {
      }
    return result;
  }
  std::vector<Val> values;
  if (it.kind == Expr::Set) {
    for (const auto& a : it.args) values.push_back(eval(*a));
  } else {
    const Val v = eval(it);
    if (v.t.b != B::Bit) fail(it.pos, "a for loop runs over a range [a:b], a set {a, b} or a bit register, found " + type_name(v.t));
    if (!v.known) dynamic(it.pos, "a loop over measured bits");
    for (int i = 0; i < v.t.w; ++i) values.push_back(make({B::Bit, 1, false}, (v.u >> i) & 1U));
  }
  for (const Val& v : values)
    if (!iterate(v)) break;
  return result;
}

Flow Interpreter::while_statement(const Stmt& s) {
  while (true) {
    const Val c = eval(*s.value);
    if (!c.known) dynamic(s.value->pos, "a 'while' condition");
    if (!truthy(c)) return Flow::Normal;
    step(s.pos);
    const Flow f = exec_block(s.body);
    if (f == Flow::Break) return Flow::Normal;
    if (f == Flow::Return) return f;
  }
}

Flow Interpreter::switch_statement(const Stmt& s) {
  const Val v = eval(*s.value);
  if (!v.known) dynamic(s.value->pos, "a 'switch' value");
  if (!is_integer(v.t.b)) fail(s.value->pos, "'switch' needs an integer, found " + type_name(v.t));
  const ast::Case* chosen = nullptr;
  const ast::Case* fallback = nullptr;
  std::set<std::int64_t> seen;
  for (const auto& c : s.cases) {
    if (c.labels.empty()) {
      if (fallback) fail(c.pos, "'switch' has two 'default' cases");
      fallback = &c;
      continue;
    }
    for (const auto& l : c.labels) {
      if (const Expr* x = non_constant(*l))
        fail(x->pos, "a case label must be a constant expression; it uses " + non_constant_what(*x));
      const long long x = const_int(*l, "a case label");
      if (!seen.insert(x).second) fail(l->pos, "case " + std::to_string(x) + " appears twice in this 'switch'");
      if (!chosen && x == as_int(v)) chosen = &c;
    }
  }
  if (!chosen) chosen = fallback;
  if (!chosen) return Flow::Normal;
  return exec_block(chosen->body);  // break and continue go to the enclosing loop: a switch is not one
}

// -------------------------------------------------------------------------------------------
// Subroutines.

void Interpreter::subroutine_definition(const Stmt& s) {
  if (!top_level()) fail(s.pos, "subroutines can only be defined at the top level");
  std::set<std::string> names;
  for (const auto& p : s.def_params)
    if (!names.insert(p.name).second) fail(p.pos, "argument '" + p.name + "' is declared twice in '" + s.name + "'");
  Symbol sym;
  sym.kind = Symbol::Sub;
  sym.def = &s;
  declare(s.name, std::move(sym), s.pos);
}

Val Interpreter::call_subroutine(const Symbol& sub, const Expr& call) {
  const Stmt& def = *sub.def;
  if (call.args.size() != def.def_params.size())
    fail(call.pos, "'" + def.name + "' takes " + std::to_string(def.def_params.size()) + " argument" +
                       (def.def_params.size() == 1 ? "" : "s") + ", found " + std::to_string(call.args.size()));
  if (call_depth_ >= p_.limits.max_call_depth)
    fail(call.pos, "subroutine calls are nested deeper than " + std::to_string(p_.limits.max_call_depth) + " levels");
  // Depth alone does not bound the work: f(n) calling f(n - 1) twice makes 2^n calls at depth n.
  if (++calls_ > p_.limits.max_subroutine_calls)
    throw ResourceLimit(where(call.pos) + ": the program made more than " + std::to_string(p_.limits.max_subroutine_calls) +
                        " subroutine calls, the limit (Limits::max_subroutine_calls; qlasim run and convert: "
                        "--max-subroutine-calls)");
  std::map<std::string, Symbol> frame;
  for (std::size_t i = 0; i < call.args.size(); ++i) {
    const ast::Param& p = def.def_params[i];
    const Expr& a = *call.args[i];
    Symbol s;
    if (p.type.base == ast::Type::Qubit) {
      const QubitRef r = resolve(a);
      s.kind = Symbol::Qubits;
      s.qubits = r.qubits;
      s.single = !p.type.sized;
      const std::size_t want = p.type.width ? static_cast<std::size_t>(const_int(*p.type.width, "a register size")) : 1;
      if (r.qubits.size() != want)
        fail(a.pos, "argument '" + p.name + "' of '" + def.name + "' takes " + std::to_string(want) + " qubit" +
                        (want == 1 ? "" : "s") + ", found " + std::to_string(r.qubits.size()));
    } else {
      s.kind = Symbol::Var;
      s.type = resolve_type(p.type);
      s.value = convert(eval(a), s.type, a.pos);
    }
    frame[p.name] = std::move(s);
  }
  const std::size_t saved_base = frame_base_;
  scopes_.push_back(std::move(frame));
  frame_base_ = scopes_.size() - 1;
  ++call_depth_;
  struct Restore {
    Interpreter& in;
    std::size_t base;
    std::string name;
    ~Restore() {
      in.scopes_.resize(in.frame_base_);
      in.frame_base_ = base;
      in.sub_name_ = std::move(name);
      --in.call_depth_;
    }
  } restore{*this, saved_base, sub_name_};
  sub_name_ = def.name;
  return_value_.reset();
  Flow f = Flow::Normal;
  for (const auto& st : def.body) {
    f = exec(*st);
    if (f != Flow::Normal) break;
  }
  if (def.return_type.base == ast::Type::None) return make_bool(false);
  if (!return_value_) fail(call.pos, "subroutine '" + def.name + "' ended without returning a value");
  const Ty rt = resolve_type(def.return_type);
  return convert(*return_value_, rt, call.pos);
}

// ---------------------------------------------------------------------------------------------

std::shared_ptr<Loaded> load_program(std::string_view text, const std::string& filename, const Limits& limits,
                                     const Inputs& inputs) {
  check_file_size(filename, text.size(), true, limits, 3);
  auto p = std::make_shared<Loaded>();
  p->limits = limits;
  p->inputs = inputs;
  std::vector<ParseError> errors;
  p->file_names.push_back(filename);
  p->files.push_back(parse_syntax(text, 0, filename, limits, errors));
  // Includes (top level only) are read now, relative to the including file.
  std::function<void(int, int)> read_includes = [&](int index, int depth) {
    for (const auto& s : p->files[static_cast<std::size_t>(index)].statements) {
      if (s->kind != Stmt::Include || s->name == "stdgates.inc" || s->name == "qelib1.inc") continue;
      const std::string& from = p->file_names[static_cast<std::size_t>(index)];
      auto err = [&](const std::string& m) { errors.emplace_back(from, s->pos.line, s->pos.column, m); };
      if (depth >= limits.max_include_depth) {
        err("includes are nested deeper than " + std::to_string(limits.max_include_depth) + " files");
        continue;
      }
      namespace fs = std::filesystem;
      fs::path base = fs::path(from).parent_path();
      if (from.empty() || from[0] == '<') base = fs::path();
      const fs::path path = base / s->name;
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) {
        err("cannot open include file '" + path.string() + "': " + (fs::exists(path, ec) ? "not a regular file" : "no such file"));
        continue;
      }
      std::string body;
      try {
        body = read_file(path.string(), limits, 3);
      } catch (const IoError& e) {  // unreadable (permissions, a failed read): an include error too
        err(e.what());
        continue;
      }
      const int k = static_cast<int>(p->files.size());
      p->file_names.push_back(path.string());
      p->files.push_back(parse_syntax(body, k, path.string(), limits, errors));
      p->includes[s.get()] = k;
      read_includes(k, depth + 1);
    }
  };
  read_includes(0, 0);
  if (!errors.empty()) throw ParseErrors(errors);
  for (const auto& [name, value] : inputs) {
    bool declared = false;
    for (const auto& f : p->files)
      for (const auto& s : f.statements)
        if (s->kind == Stmt::Decl && s->is_input && s->name == name) declared = true;
    if (!declared) throw InvalidArgument("--param " + name + "=" + value + ": '" + filename + "' declares no input '" + name + "'");
  }
  Interpreter in(*p, Interpreter::Mode::Lower, nullptr);
  in.lower(errors, p->circuit, p->why_dynamic);
  // Lowering saw only the code that ran (up to the first run-time construct, if any).
  if (errors.empty()) check_names(*p, errors);
  if (p->why_dynamic) p->reason = p->why_dynamic->what();
  if (!errors.empty()) throw ParseErrors(errors);
  p->num_clbits = p->circuit ? p->circuit->num_clbits() : in.num_clbits();
  return p;
}

void run_program(const Loaded& p, Machine& machine, std::vector<std::uint8_t>& clbits) {
  Interpreter in(p, Interpreter::Mode::Run, &machine);
  in.run(clbits);
}

}  // namespace qlasim::qasm::detail
